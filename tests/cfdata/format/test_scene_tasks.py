"""Every object of a task in a recording's scene channels: /tf frames, SceneUpdate shapes and
the scene URDF's links (stacking2's two blocks and goals, reaching's sphere goals)."""

import xml.etree.ElementTree as ET

import numpy as np
import pytest
from mcap.reader import make_reader
from mcap_protobuf.decoder import DecoderFactory

from cfdata.data.shapes import shapes
from cfdata.format import schema
from cfdata.format.denormalise import Denormaliser
from cfdata.format.reader import open_recording
from cfdata.format.scene_channels import cdr_string
from tests.helpers import make


def _scene(path):
    tf, scene, urdf = [], [], None
    with open(path, "rb") as f:
        reader = make_reader(f, decoder_factories=[DecoderFactory()])
        for _, _, message in reader.iter_messages(topics=[schema.TOPIC_ROBOT_DESCRIPTION]):
            urdf = message.data
        f.seek(0)
        topics = [schema.TOPIC_TF, schema.TOPIC_SCENE]
        for _, channel, _, decoded in reader.iter_decoded_messages(topics=topics):
            (tf if channel.topic == schema.TOPIC_TF else scene).append(decoded)
    return tf, scene, urdf


@pytest.mark.parametrize("task", ["stacking2", "reaching", "pick_and_place"])
def test_every_shape_has_a_frame_a_scene_entity_and_a_urdf_link(task, tmp_path):
    path = make(tmp_path, task, task=task, count=1, horizon=4)
    rec = open_recording(path)
    names = [s.name for s in shapes(rec.layout)]
    want = {
        "stacking2": ["tool_block_1", "tool_block_2", "goal_block_1", "goal_block_2"],
        "reaching": ["goal_60", "goal_120", "goal_300"],
        "pick_and_place": ["tool_block", "goal_block", "obstacle"],
    }[task]
    assert names == want
    tf, scene, urdf = _scene(path)
    raw = Denormaliser.from_header(rec.header)(next(rec.episodes()).observations)
    per_step = [m for m in tf if m.transforms[0].child_frame_id == want[0]]
    assert len(per_step) == sum(len(e) + 1 for e in rec.episodes())  # one a step, A's and C's
    first = {t.child_frame_id: t for t in per_step[0].transforms}
    for s in shapes(rec.layout):
        t = first[s.name].translation
        np.testing.assert_allclose([t.x, t.y, t.z], s.positions(raw)[0], atol=1e-6)
    entities = {e.id: e for e in scene[0].entities}
    assert list(entities) == want
    for s in shapes(rec.layout):
        e = entities[s.name]
        prim = e.cubes[0] if s.geometry == "box" else e.spheres[0]
        np.testing.assert_allclose(
            [prim.size.x, prim.size.y, prim.size.z], s.sizes(raw)[0], atol=1e-6
        )
    assert urdf is not None and urdf[:4] == cdr_string("")[:4]  # CDR, little-endian
    links = {link.get("name") for link in ET.fromstring(urdf[8:-1].decode()).iter("link")}
    assert set(want) <= links


def test_reachings_goals_are_spheres_and_stackings_blocks_have_their_own_colours(tmp_path):
    from cfdata.data.task_layouts import layout_for

    reach = shapes(layout_for("reaching"))
    assert {s.geometry for s in reach} == {"sphere"}
    blocks = [s for s in shapes(layout_for("stacking2")) if s.kind == "object"]
    assert blocks[0].color != blocks[1].color
