"""Scene interop: a recording alone poses the robot, block and goal in tools this toolkit did not
write: the plain `mcap` reader (composing `/tf` gives the recorded fingertips) and Rerun's own
MCAP importer (`rerun mcap convert`, read back with Rerun's reader)."""

import os
import shutil
import subprocess
import sys
import time
import xml.etree.ElementTree as ET
from pathlib import Path

import numpy as np
import pytest
from mcap.reader import make_reader
from mcap_protobuf.decoder import DecoderFactory

from cfdata.data.layout import JOINT_NAMES, LAYOUT, ROOT_FRAME, TIP_FRAMES
from cfdata.data.urdf import assets_dir, quat_mul, quat_rotate
from cfdata.format import schema
from cfdata.format.denormalise import Denormaliser
from cfdata.format.reader import open_recording
from cfdata.recording.config import RecordConfig
from cfdata.recording.recorder import record
from tests.helpers import TINY


def _decoded(path):
    with open(path, "rb") as f:
        reader = make_reader(f, decoder_factories=[DecoderFactory()])
        for _, channel, message, decoded in reader.iter_decoded_messages(
            topics=[schema.TOPIC_TF, schema.TOPIC_JOINTS, schema.TOPIC_SCENE]
        ):
            yield channel.topic, message.log_time, decoded


def _world_positions(poses: dict[str, tuple], frame: str) -> np.ndarray:
    """Compose parent -> child transforms up to the world: ``frame``'s position."""
    pos, rot = np.zeros(3), np.array([0.0, 0.0, 0.0, 1.0])
    while frame in poses:
        parent, t, q = poses[frame]
        pos, rot = t + quat_rotate(q, pos), quat_mul(q, rot)
        frame = parent
    assert frame == ROOT_FRAME
    return pos


def test_composing_tf_gives_the_recorded_fingertips_block_and_goal(cf_file):
    rec = open_recording(cf_file)
    episodes = list(rec.episodes())
    raw = Denormaliser.from_header(rec.header)(np.concatenate([e.observations for e in episodes]))
    poses: dict[str, tuple] = {}
    row, checked = -1, 0
    for topic, _, msg in _decoded(cf_file):
        if topic == schema.TOPIC_JOINTS:
            assert [j.name for j in msg.joints] == list(JOINT_NAMES)
            continue
        if topic == schema.TOPIC_SCENE:
            block = next(e for e in msg.entities if e.id == "tool_block").cubes[0]
            size = raw[row, LAYOUT.slice("tool_block.size")]
            np.testing.assert_allclose([block.size.x, block.size.y, block.size.z], size)
            continue
        for t in msg.transforms:
            v, q = t.translation, t.rotation
            poses[t.child_frame_id] = (
                t.parent_frame_id,
                np.array([v.x, v.y, v.z]),
                np.array([q.x, q.y, q.z, q.w]),
            )
        if "tool_block" not in {t.child_frame_id for t in msg.transforms}:
            continue  # an episode's fixed joints
        row += 1
        tips = np.stack([_world_positions(poses, f) for f in TIP_FRAMES])
        recorded = raw[row, LAYOUT.slice("robot.end_effector_positions")].reshape(3, 3)
        np.testing.assert_allclose(tips, recorded, atol=1e-6)
        block = _world_positions(poses, "tool_block")
        np.testing.assert_allclose(block, raw[row, LAYOUT.slice("tool_block.cartesian_position")])
        checked += 1
    assert checked == len(raw)


def test_log_times_start_at_the_recorded_start_time(tmp_path):
    fixed = record(RecordConfig(out=tmp_path / "a.mcap", start_time=1.8e9, **{**TINY, "count": 1}))
    now = time.time()
    default = record(RecordConfig(out=tmp_path / "b.mcap", **{**TINY, "count": 1}))
    for path, start in ((fixed[0], 1.8e9), (default[0], now)):
        header = open_recording(path).header
        with open(path, "rb") as f:
            first = min(m.log_time for _, _, m in make_reader(f).iter_messages())
        assert first == header.start_time_ns
        assert abs(first / 1e9 - start) < 60


def _imported_tf_parents(rrd: Path) -> dict[str, str]:
    """child frame -> parent frame of every Transform3D the importer made of ``/tf`` (read by
    chunk: a dataframe view keeps one row per time, and /tf has many transforms per time)."""
    from rerun.chunk import RrdReader

    reader = RrdReader(rrd)
    (entry,) = reader.recordings()
    out = {}
    for chunk in reader.stream(store=entry):
        if chunk.entity_path != "/tf":
            continue
        batch = chunk.to_record_batch()
        cols = {n.rsplit(":", 1)[-1]: n for n in batch.schema.names if "Transform3D:" in n}
        if "child_frame" not in cols:
            continue
        children = batch.column(cols["child_frame"]).to_pylist()
        for kids, dads in zip(
            children, batch.column(cols["parent_frame"]).to_pylist(), strict=True
        ):
            out.update(zip(kids or [], dads or [], strict=True))
    return out


@pytest.mark.slow
def test_rerun_importer_shows_the_robot_block_and_goal_from_the_file(cf_file, tmp_path):
    from tests.rrd import recording

    rerun = shutil.which("rerun", path=str(Path(sys.executable).parent))
    out = tmp_path / "imported.rrd"
    env = {**os.environ, "ROS_PACKAGE_PATH": assets_dir(), "RERUN_ANALYTICS": "0"}
    r = subprocess.run(
        [rerun, "mcap", "convert", str(cf_file), "-o", str(out)], capture_output=True, env=env
    )
    assert r.returncode == 0, r.stderr.decode()[-2000:]
    store = recording(out)
    names = {c.name.split(":")[0] for c in store.schema()}
    rec = open_recording(cf_file)
    urdf = rec.header.robot_urdf
    links = {ln.get("name") for ln in ET.fromstring(urdf).iter("link")}
    visuals = {n.split("/")[3] for n in names if "/visual_geometries/" in n}
    assert {"tool_block", "goal_block", "finger_upper_link_0", "finger_lower_link_240"} <= visuals
    assert visuals - {"tool_block", "goal_block"} <= links
    meshes = [
        c.name
        for c in store.schema()
        if "/visual_geometries/finger_" in c.name and "Asset3D:blob" in c.name
    ]
    assert meshes, "the URDF's meshes were not resolved"
    block = (
        "/trifingeredu/visual_geometries/tool_block/visual_0"
        if any(n.startswith("/trifingeredu") for n in names)
        else None
    )
    assert block is not None
    frame = store.reader(index=None, contents=block).to_pandas()
    assert frame[f"{block}:CoordinateFrame:frame"].iloc[0][0] == "tool_block"
    half = frame[f"{block}:Boxes3D:half_sizes"].iloc[0][0]
    size = Denormaliser.from_header(rec.header)(next(rec.episodes()).observations[:1])[0]
    np.testing.assert_allclose(half, size[LAYOUT.slice("tool_block.size")] / 2, atol=1e-6)
    parents = _imported_tf_parents(out)
    for link in visuals:  # every shown link hangs from the world through /tf
        while link in parents:
            link = parents[link]
        assert link == ROOT_FRAME


def test_the_cubes_are_written_at_the_first_step_and_when_a_size_changes():
    from cfdata.format.scene_channels import SceneChannels

    raw = np.zeros((8, LAYOUT.dim))
    raw[:, LAYOUT.slice("tool_block.size")] = 0.065
    raw[5:, LAYOUT.slice("tool_block.size")] = 0.08  # a size intervention at step 5
    sent = []  # as the writer does: each message serialised when it is added

    def add(topic, t, msg, seq=0):
        sent.append((topic, t, type(msg).FromString(msg.SerializeToString())))

    scene = SceneChannels(add, lambda *a: None, lambda *a: None, None)
    scene.episode(raw, np.arange(8) * 10)
    cubes = [(t, msg) for topic, t, msg in sent if topic == schema.TOPIC_SCENE]
    assert [t for t, _ in cubes] == [0, 50]
    assert [m.entities[0].cubes[0].size.x for _, m in cubes] == [0.065, 0.08]
