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


def _sharded(folder, shards, sizes=True):
    """``d.manifest.json`` in ``folder`` over copies of ``shards``, as the recorder writes it
    (or without the shards' sizes, as manifests written before them)."""
    import json

    from cfdata.datasets.manifest import write_manifest

    folder.mkdir(exist_ok=True)
    files = []
    for k, src in enumerate(shards):
        files.append(folder / f"d-{k + 1:02d}of{len(shards):02d}.mcap")
        files[-1].write_bytes(src.read_bytes())
    items = [range(3 * k, 3 * k + 3) for k in range(len(files))]
    manifest = write_manifest(folder / "d.mcap", files, items, {})
    if not sizes:
        obj = json.loads(manifest.read_text())
        for entry in obj["shards"]:
            entry.pop("size")
        manifest.write_text(json.dumps(obj))
    return manifest, files


def test_a_shard_that_is_not_the_one_its_manifest_names_fails(cf_file, fit_file, tmp_path):
    import json

    from cfdata.cli import app
    from tests.cli import invoke

    manifest, files = _sharded(tmp_path / "new", [cf_file, cf_file])
    assert invoke(app, "validate", manifest).exit_code == 0
    files[1].write_bytes(fit_file.read_bytes())  # another sound recording in its place
    r = invoke(app, "validate", manifest)
    assert r.exit_code == 1, r.output
    assert f"{files[1]}: FAILED" in r.output and "d.manifest.json gives" in r.output
    assert f"{files[0]}: ok" in r.output

    old, files = _sharded(tmp_path / "old", [cf_file, cf_file], sizes=False)
    data = bytearray(files[0].read_bytes())
    data[len(data) // 2] ^= 0x01  # the same size: only the hash tells
    files[0].write_bytes(bytes(data))
    r = invoke(app, "validate", "--json", old)
    assert r.exit_code == 1, r.output
    problems = json.loads(r.output)[0]["problems"]
    assert problems[0] == "manifest: its SHA-256 is not the one d.manifest.json gives"

    files[1].write_bytes(b"not a recording")  # a shard that cannot be read is still reported
    r = invoke(app, "validate", old)
    assert r.exit_code == 1 and "Traceback" not in r.output, r.output
    assert f"{files[1]}: FAILED" in r.output and "unreadable" in r.output
