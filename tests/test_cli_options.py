"""Every out-of-range option of every command: one line, exit 2, nothing written."""

import pytest
from typer.testing import CliRunner

from cfdata.cli import app as cfdata_app
from cfmodels.cli import app as cfmodels_app
from cftrain.cli import app as cftrain_app
from tests.cli import one_line_error

#: What a --task error names: every task.
FIVE_TASKS = "is not one of 'reaching', 'pushing', 'picking', 'pick_and_place', 'stacking2'"


@pytest.mark.parametrize(
    "args,expected",
    [
        (["record", "--seed", "-1"], "--seed"),
        (["record", "--count", "0"], "--count"),
        (["record", "--horizon", "1"], "--horizon"),
        (["record", "--workers", "0"], "--workers"),
        (["record", "--max-attempts", "0"], "--max-attempts"),
        (["record", "--horizon", "500"], "at most 417"),
        (["record", "--count", "2", "--workers", "3"], "a shard would be empty"),
        (["view", "{cf}", "--triplets", "5-2", "--out", "{tmp}/v.rrd"], "cannot read the indices"),
        (["view", "{cf}", "--triplets", "", "--out", "{tmp}/v.rrd"], "--triplets is empty"),
        (["record", "--confounders", "mass"], "unknown intervention target"),
        (["record", "--intervene", "none"], "needs a do-intervention"),
        (["record", "--intervene", "none", "--mode", "paper"], "needs a do-intervention"),
        (["validate", "{cf}", "--resimulate", "-1"], "--resimulate"),
        (["view", "{cf}", "--seed", "-1", "--out", "{tmp}/v.rrd"], "--seed"),
        (["view", "{cf}", "--limit", "0", "--out", "{tmp}/v.rrd"], "--limit"),
    ],
)
def test_cfdata_options(args, expected, cf_file, tmp_path):
    args = [a.format(cf=cf_file, tmp=tmp_path) for a in args]
    if args[0] == "record":
        args += ["--out", str(tmp_path / "x.mcap")]
    line = one_line_error(CliRunner().invoke(cfdata_app, args))
    assert expected in line
    assert not list(tmp_path.iterdir())


@pytest.mark.parametrize(
    "args,expected",
    [
        (["fit", "{fit}", "--seed", "-1"], "--seed"),
        (["fit", "{fit}", "--epochs", "0"], "epochs"),
        (["fit", "{fit}", "--val-fraction", "1.5"], "val fraction"),
        (["fit", "{fit}", "--hidden", "0"], "--hidden"),
        (["eval", "{fit}", "--model", "{tmp}/none", "--seed", "-1"], "--seed"),
        (["fit", "{fit}", "--contrastive", "-1"], "loss weights"),
        (["fit", "{fit}", "--lr", "nan"], "--lr must be finite"),
        (["fit", "{fit}", "--cache-dir", "{fit}"], "is a file, not a folder"),
        (["fit", "{fit}", "--cache-dir", "{fit}/sub"], "cannot write"),
    ],
)
def test_cfmodels_options(args, expected, fit_file, tmp_path):
    args = [a.format(fit=fit_file, tmp=tmp_path) for a in args] + ["--out", str(tmp_path / "m")]
    if args[0] == "eval":
        args = args[:-2]
    line = one_line_error(CliRunner().invoke(cfmodels_app, args))
    assert expected in line
    assert not (tmp_path / "m").exists()


@pytest.mark.parametrize(
    "args,expected",
    [
        (["sac", "--seed", "-1"], "--seed"),
        (["sac", "--steps", "0"], "steps"),
        (["sac", "--threads", "0"], "--threads"),
        (["sac", "--gamma", "1.5"], "--gamma"),
        (["sac", "--buffer-size", "10", "--batch-size", "64"], "--buffer-size"),
        (["sac", "--learning-starts", "-1"], "--learning-starts"),
        (["sac", "--learning-rate", "inf"], "--learning-rate"),
        (["sac", "--variant", "cf-intervene"], "needs --cf-model"),
        (["eval", "--actor", "pretrained", "--seed", "-1"], "--seed"),
        (["eval", "--actor", "pretrained", "--episodes", "0"], "--episodes"),
        (["eval", "--actor", "pretrained", "--protocols", "P0,P12"], "unknown protocols"),
        (["eval"], "give a run folder"),
        (["report", "{tmp}"], "no scores.json"),
    ],
)
def test_cftrain_options(args, expected, tmp_path):
    args = [a.format(tmp=tmp_path) for a in args]
    if args[0] == "sac":
        args += ["--out", str(tmp_path / "run")]
    line = one_line_error(CliRunner().invoke(cftrain_app, args))
    assert expected in line
    assert not (tmp_path / "run").exists()


@pytest.mark.parametrize(
    "tool,args,expected",
    [
        ("cfmodels", ["fit", "x.mcap", "--preset", "huge"], "is not one of 'paper', 'default'"),
        ("cfmodels", ["fit", "x.mcap", "--device", "tpu"], "is not one of 'auto', 'cpu', 'cuda'"),
        ("cfdata", ["record", "--task", "walking"], FIVE_TASKS),
        ("cftrain", ["eval", "--task", "walking"], FIVE_TASKS),
        ("cftrain", ["sac", "--task", "stacking"], FIVE_TASKS),
        ("cftrain", ["report", "r", "--metric", "best"], "is not one of"),
        ("cfdata", ["record", "--intervene", "goal_pose,block_pose"], "is not one of 'default'"),
        ("cftrain", ["sac", "--rep-mode", "constnat"], "is not one of 'default', 'constant'"),
        ("cftrain", ["sac", "--rep-mode", "Constant"], "is not one of 'default', 'constant'"),
        ("cftrain", ["sac", "--net-arch", "abc"], "--net-arch: cannot read 'abc'"),
        ("cfdata", ["info", "--no-such-option"], "No such option"),
        ("cfdata", ["info"], "Missing argument"),
    ],
)
def test_usage_errors_are_one_line_from_the_real_entry_point(tool, args, expected, tmp_path):
    import subprocess
    import sys

    r = subprocess.run(
        [sys.executable, "-m", tool, *args], capture_output=True, text=True, cwd=tmp_path
    )
    lines = [ln for ln in (r.stdout + r.stderr).splitlines() if ln.strip()]
    assert r.returncode == 2 and len(lines) == 1, r.stdout + r.stderr
    assert lines[0].startswith("error:") and expected in lines[0]
    assert not list(tmp_path.iterdir())


@pytest.mark.parametrize("tool", ["cfdata", "cfmodels", "cftrain"])
def test_version(tool):
    import subprocess
    import sys
    from importlib.metadata import version

    r = subprocess.run([sys.executable, "-m", tool, "--version"], capture_output=True, text=True)
    assert r.returncode == 0 and r.stdout.strip() == f"{tool} {version('causalcf')}"


def test_every_task_option_offers_the_five_tasks():
    import typer

    from cfdata.data.tasks import TASK_NAMES

    found = []
    for app in (cfdata_app, cfmodels_app, cftrain_app):
        group = typer.main.get_command(app)
        for name, command in group.commands.items():
            for param in command.params:
                if param.name != "task":
                    continue
                found.append(name)
                choices = getattr(param.type, "choices", None)
                if choices is not None:
                    assert tuple(choices) == TASK_NAMES, name
                else:  # a free string, checked by the command: its help names them
                    assert all(t in param.help for t in TASK_NAMES), name
    assert {"record", "sac", "eval", "layout"} <= set(found)
