"""``validate``: each check can fail, on a recording doctored through the real writer."""

from dataclasses import replace

import pytest

from cfdata.format.denormalise import Denormaliser
from cfdata.format.reader import open_recording
from cfdata.format.writer import RecordingWriter
from cfdata.recording.validate import validate
from tests.helpers import RawHeader


def _rewrite(src, dst, edit_episode=lambda ep: ep, edit_link=lambda link: link):
    rec = open_recording(src)
    links = {}
    for link in rec.triplet_links():
        links.setdefault(link.counterfactual_episode, []).append(edit_link(link))
    with RecordingWriter(dst, rec.header, Denormaliser.from_header(rec.header)) as w:
        for ep in rec.episodes():
            w.write_episode(edit_episode(ep), links.get(ep.episode, []))
    return open_recording(dst)


def test_an_untouched_copy_validates(cf_file, tmp_path):
    assert validate(_rewrite(cf_file, tmp_path / "same.mcap")).ok


def test_a_label_that_is_not_the_simulated_value_fails(cf_file, tmp_path):
    def relabel(link):
        return replace(link, confounders={**link.confounders, "block_mass": (0.5,)})

    report = validate(_rewrite(cf_file, tmp_path / "label.mcap", edit_link=relabel))
    assert not report.ok
    assert any("block_mass" in p and "labelled" in p for p in report.problems)


def test_a_start_state_that_differs_between_a_and_c_fails(cf_file, tmp_path):
    def heavier(ep):
        if ep.role != "counterfactual":
            return ep
        state = {**ep.initial_state, "tool_block": {**ep.initial_state["tool_block"], "mass": 0.3}}
        return replace(ep, initial_state=state)

    report = validate(_rewrite(cf_file, tmp_path / "state.mcap", edit_episode=heavier))
    assert any("differs between the starts of A" in p for p in report.problems)


@pytest.mark.parametrize("field", ["task", "mode", "config", "dt"])
def test_a_header_without_a_field_is_one_line(cf_file, tmp_path, field):
    from typer.testing import CliRunner

    from cfdata.cli import app
    from tests.cli import one_line_error

    rec = open_recording(cf_file)
    header = RawHeader({k: v for k, v in rec.header.to_metadata().items() if k != field})
    out = tmp_path / "bad.mcap"
    with RecordingWriter(out, header, Denormaliser.from_header(rec.header)) as w:
        for ep in rec.episodes():
            w.write_episode(ep)
    for command in ("info", "validate"):
        line = one_line_error(CliRunner().invoke(app, [command, str(out)]))
        assert repr(field) in line
