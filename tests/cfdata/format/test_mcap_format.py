"""The files are plain MCAP: a generic reader decodes them with the embedded schemas."""

import numpy as np
import pytest
from mcap.reader import make_reader
from mcap_protobuf.decoder import DecoderFactory
from mcap_ros2.decoder import DecoderFactory as Ros2DecoderFactory

from cfdata.base.errors import CorruptRecordingError, SchemaVersionError
from cfdata.format import schema
from cfdata.format.denormalise import Denormaliser
from cfdata.format.reader import open_recording
from cfdata.format.recover import recover
from cfdata.format.writer import RecordingWriter
from tests.helpers import RawHeader


def test_generic_reader_decodes_every_topic_without_cfdata(cf_file):
    with open(cf_file, "rb") as f:
        reader = make_reader(f, decoder_factories=[DecoderFactory(), Ros2DecoderFactory()])
        summary = reader.get_summary()
        schemas = {s.name for s in summary.schemas.values()}
        assert {
            "foxglove.FrameTransforms",
            "foxglove.JointStates",
            "cfdata.Step",
            "cfdata.EpisodeInfo",
            "cfdata.InterventionEvent",
            "cfdata.TripletLink",
        } <= schemas
        encodings = {s.name: s.encoding for s in summary.schemas.values()}
        assert encodings.pop("std_msgs/msg/String") == "ros2msg"  # the robot description
        assert set(encodings.values()) == {"protobuf"}
        topics = {}
        for _, channel, _, msg in reader.iter_decoded_messages():
            topics.setdefault(channel.topic, []).append(msg)
    steps = topics[schema.TOPIC_STEP]
    rec = open_recording(cf_file)
    assert len(steps) == sum(len(e) + 1 for e in rec.episodes())
    assert len(steps[0].observation) == 56 and len(steps[1].action) == 9
    fixed, tf = topics[schema.TOPIC_TF][:2]  # per episode the fixed joints, then every step
    assert "base_link" in {t.child_frame_id for t in fixed.transforms}
    assert {t.child_frame_id for t in tf.transforms} == {
        "tool_block",
        "goal_block",
        *(
            f"finger_{part}_link_{k}"
            for k in (0, 120, 240)
            for part in ("upper", "middle", "lower")
        ),
    }
    block = next(t for t in tf.transforms if t.child_frame_id == "tool_block")
    start = rec.episode(0).initial_state["tool_block"]["cartesian_position"]
    np.testing.assert_allclose(
        [block.translation.x, block.translation.y, block.translation.z], start, atol=1e-5
    )  # physical metres, not normalised values
    assert len(topics[schema.TOPIC_JOINTS][0].joints) == 9
    ivs = topics[schema.TOPIC_INTERVENTION]
    assert {m.target for m in ivs} == {"block_mass", "floor_friction", "goal_pose"}
    assert len(topics[schema.TOPIC_TRIPLET]) == 3
    (description,) = topics[schema.TOPIC_ROBOT_DESCRIPTION]
    assert (
        description.data.rstrip().endswith("</robot>")
        and 'link name="tool_block"' in description.data
    )
    scenes = topics[schema.TOPIC_SCENE]  # once per episode: the cubes ride on their /tf frames
    assert len(scenes) == len(list(rec.episodes()))
    assert {(e.id, e.frame_id) for e in scenes[0].entities} == {
        ("tool_block", "tool_block"),
        ("goal_block", "goal_block"),
    }


def test_file_metadata_names_the_layout_and_versions(cf_file):
    rec = open_recording(cf_file)
    h = rec.header
    assert h.schema_version == schema.SCHEMA_VERSION
    names = h.observation_names
    assert len(names) == 56 and names[0] == "robot.time_left_for_task"
    assert {"causal-world", "pybullet", "mcap"} <= set(h.versions)
    assert h.spaces["B"]["tool_block"]["mass"] == [0.045, 0.1]


def _write(path, header):
    d = Denormaliser(np.zeros(56), np.ones(56), np.ones(56, bool))
    RecordingWriter(path, RawHeader(header), d).close()


def test_unknown_schema_version_is_refused(tmp_path, cf_file):
    header = {**open_recording(cf_file).header.to_metadata(), "schema_version": "99"}
    _write(tmp_path / "v99.mcap", header)
    with pytest.raises(SchemaVersionError, match="schema version 99 is not supported"):
        open_recording(tmp_path / "v99.mcap")


def test_non_cfdata_and_garbage_files_are_refused(tmp_path):
    (tmp_path / "junk.mcap").write_bytes(b"hello world" * 10)
    with pytest.raises(CorruptRecordingError, match="not an MCAP file"):
        open_recording(tmp_path / "junk.mcap")
    from mcap.writer import Writer

    with open(tmp_path / "other.mcap", "wb") as f:
        w = Writer(f)
        w.start(profile="ros2", library="test")
        w.finish()
    with pytest.raises(CorruptRecordingError, match="not a cfdata recording"):
        open_recording(tmp_path / "other.mcap")
    _write(tmp_path / "noversion.mcap", {"task": "pushing"})
    with pytest.raises(CorruptRecordingError, match="no schema version"):
        open_recording(tmp_path / "noversion.mcap")


def test_truncated_file_keeps_complete_episodes_and_recovers(tmp_path, cf_file):
    data = cf_file.read_bytes()
    cut = tmp_path / "cut.mcap.partial"
    cut.write_bytes(data[: int(len(data) * 0.6)])
    rec = open_recording(cut)
    n = len(list(rec.episodes()))
    assert not rec.complete and rec.torn and 0 < n < 6
    fixed = recover(cut)
    assert fixed.path == tmp_path / "cut.mcap" and fixed.complete
    assert len(list(fixed.episodes())) == n
    for a, b in zip(rec.episodes(), fixed.episodes(), strict=True):
        np.testing.assert_array_equal(a.observations, b.observations)
    with open(fixed.path, "rb") as f:  # the recovered file is indexed for any MCAP reader
        assert make_reader(f).get_summary() is not None


def test_header_bounds_map_observations_back_to_metres(cf_file):
    from cfdata.data.layout import LAYOUT

    rec = open_recording(cf_file)
    ep = rec.episode(0)
    raw = Denormaliser.from_header(rec.header)(ep.observations[:1])
    pos = raw[0, LAYOUT.slice("tool_block.cartesian_position")]
    np.testing.assert_allclose(pos, ep.initial_state["tool_block"]["cartesian_position"], atol=1e-5)
