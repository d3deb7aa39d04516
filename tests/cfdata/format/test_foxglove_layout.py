"""The Foxglove layout in docs/foxglove (scripts/foxglove_layout.py writes it) names only
topics and fields a cfdata recording has."""

import json
import re
from pathlib import Path

from mcap.reader import make_reader
from mcap_protobuf.decoder import DecoderFactory

LAYOUT = Path(__file__).resolve().parents[3] / "docs/foxglove/cfdata-layout.json"


def _panels(node):
    if node.get("type") == "panel":
        yield node
    for item in node.get("items", []):
        yield from _panels(item["content"])


def test_the_layout_shows_topics_and_fields_the_recording_has(cf_file):
    layout = json.loads(LAYOUT.read_text())
    panels = list(_panels(layout["content"]))
    assert {p["panelType"] for p in panels} == {"ThreeDee", "Plot"}
    with open(cf_file, "rb") as f:
        decoded = {}
        for _, channel, _, message in make_reader(
            f, decoder_factories=[DecoderFactory()]
        ).iter_decoded_messages(topics=["/cfdata/episode", "/cfdata/step"]):
            decoded.setdefault(channel.topic, message)
    with open(cf_file, "rb") as f:
        topics = {c.topic for c in make_reader(f).get_summary().channels.values()}
    three_d = next(p for p in panels if p["panelType"] == "ThreeDee")
    assert set(three_d["config"]["topics"]) <= topics and "/robot_description" in topics
    paths = [s["value"] for p in panels if p["panelType"] == "Plot" for s in p["config"]["paths"]]
    assert len(paths) == 3
    for path in paths:
        topic, _, field = path.partition(".")
        assert topic in decoded, path
        message = decoded[topic]
        name = re.match(r"[a-z_]+", field).group(0)
        value = getattr(message, name)  # the field exists on the topic's message
        selected = re.search(r'\{name=="([a-z_]+)"\}', field)
        if selected:
            assert selected.group(1) in {v.name for v in value}, path
