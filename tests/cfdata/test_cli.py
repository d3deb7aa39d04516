"""The cfdata CLI in-process (:func:`tests.cli.invoke`): happy paths and bad input (exit 2,
one line)."""

import json
from pathlib import Path

import pytest

from cfdata.cli import app
from tests.cli import invoke


def test_record_info_validate(tmp_path):
    out = tmp_path / "r.mcap"
    r = invoke("cfdata", "record", "--count", 2, "--horizon", 5, "--seed", 3, "--out", out)
    assert r.exit_code == 0, r.output
    info = json.loads(invoke("cfdata", "info", "--json", out).output)
    assert {
        k: info[k]
        for k in ("schema_version", "task", "mode", "episodes", "triplets", "steps", "complete")
    } == {
        "schema_version": 2,
        "task": "pushing",
        "mode": "counterfactual",
        "episodes": 4,
        "triplets": 2,
        "steps": 16,
        "complete": True,
    }
    table = invoke("cfdata", "info", out)
    assert table.exit_code == 0 and "counterfactual" in table.output
    v = invoke("cfdata", "validate", out, "--resimulate", 2)
    assert v.exit_code == 0 and "max deviation 0" in v.output


def test_plain_mode_defaults_to_no_confounders(tmp_path):
    out = tmp_path / "p.mcap"
    r = invoke(
        "cfdata",
        "record",
        "--mode",
        "plain",
        "--count",
        1,
        "--episode-steps",
        5,
        "--intervene",
        "goal_pose",
        "--out",
        out,
    )
    assert r.exit_code == 0, r.output
    info = json.loads(invoke("cfdata", "info", "--json", out).output)
    assert info["interventions"] == {"goal_pose": 1} and info["triplets"] == 0


@pytest.mark.parametrize(
    "args,message",
    [
        (["record", "--confounders", "mass"], "unknown intervention target 'mass'"),
        (["record", "--count", "0"], "--count must be at least 1"),
        (["record", "--actor", "nope"], "unknown actor"),
        (["record", "--confounders", "goal_pose"], "both a confounder and the do-intervention"),
        (["record", "--out", "/proc/cfdata/x.mcap", "--count", "1"], "cannot"),
        (["record", "--out", "x.txt"], "must end in .mcap"),
        (["info", "missing.mcap"], "no such recording"),
        (["validate", "missing.mcap"], "no such recording"),
        (["recover", "missing.mcap"], "no such recording"),
    ],
)
def test_bad_input_exits_2_with_one_line(args, message):
    r = invoke("cfdata", *args)
    assert r.exit_code == 2, r.output
    lines = [ln for ln in r.output.splitlines() if ln.strip()]
    assert len(lines) == 1 and message in lines[0] and "Traceback" not in r.output


def test_existing_output_is_never_overwritten_without_force(tmp_path):
    out = tmp_path / "keep.mcap"
    assert invoke("cfdata", "record", "--count", 1, "--horizon", 3, "--out", out).exit_code == 0
    before = out.read_bytes()
    r = invoke("cfdata", "record", "--count", 1, "--horizon", 3, "--seed", 9, "--out", out)
    assert r.exit_code == 2 and "already exists" in r.output
    assert out.read_bytes() == before
    assert (
        invoke(
            "cfdata", "record", "--count", 1, "--horizon", 3, "--seed", 9, "--out", out, "--force"
        ).exit_code
        == 0
    )
    assert out.read_bytes() != before


def test_corrupt_and_truncated_files_exit_2(tmp_path, cf_file):
    bad = tmp_path / "bad.mcap"
    bad.write_bytes(b"\x00" * 100)
    r = invoke("cfdata", "info", bad)
    assert r.exit_code == 2 and "not an MCAP file" in r.output
    cut = tmp_path / "cut.mcap"
    cut.write_bytes(cf_file.read_bytes()[:20])
    r = invoke("cfdata", "info", "--json", cut)
    assert r.exit_code == 2 and "not a cfdata recording" in r.output


def test_validate_flags_an_incomplete_file(tmp_path, cf_file):
    cut = tmp_path / "half.mcap.partial"
    data = cf_file.read_bytes()
    cut.write_bytes(data[: len(data) // 2])
    r = invoke("cfdata", "validate", cut)
    assert r.exit_code == 1 and "incomplete" in r.output


def test_json_from_validate_recover_and_record(cf_file, tmp_path):
    import json

    from tests.cli import invoke

    r = invoke(app, "validate", "--json", cf_file)
    (report,) = json.loads(r.output)
    assert r.exit_code == 0 and report["ok"] and report["checked"]["triplets"] > 0
    partial = tmp_path / "x.mcap.partial"
    partial.write_bytes(cf_file.read_bytes())
    r = invoke(app, "recover", "--json", partial)
    assert r.exit_code == 0 and json.loads(r.output)["complete"] is True
    out = tmp_path / "r.mcap"
    r = invoke(app, "record", "--json", "--count", 2, "--horizon", 5, "--out", out)
    assert r.exit_code == 0, r.output
    (summary,) = json.loads(r.output[r.output.index("[") :])
    assert summary["triplets"] == 2 and summary["path"] == str(out)


def test_off_a_terminal_progress_is_a_plain_line_at_an_interval(tmp_path):
    from tests import cli

    out = tmp_path / "p.mcap"
    r = cli.run_subprocess(
        "cfdata",
        "record",
        "--count",
        2,
        "--horizon",
        6,
        "--out",
        out,
        env={"CFDATA_PROGRESS_INTERVAL": "0"},
    )
    assert r.exit_code == 0, r.output
    lines = [ln for ln in r.output.splitlines() if ln.startswith("recording counterfactual:")]
    assert "recording counterfactual: 2/2" in lines[-1]  # the last line when it stops
    assert len(lines) >= 2  # and lines along the way


def test_info_takes_a_folder_as_every_command_does(cf_file):
    r = invoke("cfdata", "info", "--json", cf_file.parent)
    assert r.exit_code == 0, r.output
    rows = json.loads(r.output)
    assert cf_file.name in {
        Path(row["path"]).name for row in (rows if isinstance(rows, list) else [rows])
    }
