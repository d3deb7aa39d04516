"""`cfdata export` whatever the format: refusals, --force, the folder swap."""

import pytest

from tests import cli
from tests.cli import invoke, one_line_error


def test_export_bad_input(cf_file, parquet, tmp_path):
    assert "exists" in one_line_error(invoke("cfdata", "export", cf_file, "--out", parquet))
    assert "--format minari" in one_line_error(
        invoke("cfdata", "export", cf_file, "--out", tmp_path / "x", "--dataset-id", "a/b-v0")
    )
    assert "--dataset-id" in one_line_error(
        invoke(
            "cfdata",
            "export",
            cf_file,
            "--format",
            "minari",
            "--out",
            tmp_path,
            "--dataset-id",
            "../x",
        )
    )
    before = (parquet / "steps.parquet").read_bytes()
    assert invoke("cfdata", "export", cf_file, "--out", parquet, "--force").exit_code == 0
    assert (parquet / "steps.parquet").read_bytes() == before  # deterministic


def test_force_replaces_an_earlier_export_and_nothing_else(cf_file, tmp_path):
    out = tmp_path / "e"
    assert cli.run_subprocess("cfdata", "export", cf_file, "--out", out).exit_code == 0
    assert (out / ".cfdata-written.json").is_file()
    assert cli.run_subprocess("cfdata", "export", cf_file, "--out", out, "--force").exit_code == 0
    (out / "notes.txt").write_text("mine")  # a user's file in the earlier export
    r = cli.run_subprocess("cfdata", "export", cf_file, "--out", out, "--force")
    assert "did not write (notes.txt)" in cli.one_line_error(r)
    assert (out / "notes.txt").read_text() == "mine" and (out / "steps.parquet").is_file()
    own = tmp_path / "mine"
    own.mkdir()
    (own / "notes.txt").write_text("mine")  # a folder the export never wrote
    r = cli.run_subprocess("cfdata", "export", cf_file, "--out", own, "--force")
    assert "not written by this toolkit" in cli.one_line_error(r)
    assert [p.name for p in own.iterdir()] == ["notes.txt"]
    assert not list(tmp_path.glob("*.lock"))  # refused commands leave no lock behind


def test_a_swap_keeps_the_old_folder_when_the_new_one_cannot_move_in(tmp_path):
    """Both exports swap through one helper: the old folder is moved aside, the new one moved
    in, and only then is the old one deleted; a new folder that cannot be renamed (here, gone
    before its rename) leaves the old one in place and nothing beside it."""
    from cfdata.base.atomic import swap_folder

    out = tmp_path / "e"
    out.mkdir()
    (out / "steps.parquet").write_bytes(b"old")
    with pytest.raises(FileNotFoundError):
        swap_folder(tmp_path / "e.partial-gone", out)
    assert (out / "steps.parquet").read_bytes() == b"old"
    assert [p.name for p in tmp_path.iterdir()] == ["e"]
    new = tmp_path / "n"
    new.mkdir()
    (new / "steps.parquet").write_bytes(b"new")
    swap_folder(new, out)
    assert (out / "steps.parquet").read_bytes() == b"new"
    assert [p.name for p in tmp_path.iterdir()] == ["e"]
