import json
import subprocess
import sys

import numpy as np
import pytest

from cftrain.evaluation.evaluate import PROTOCOLS
from tests.cli import invoke

TRAIN = [
    "--steps",
    "40",
    "--learning-starts",
    "20",
    "--batch-size",
    "8",
    "--checkpoint-every",
    "20",
]
EVAL = ["--protocols", "P0,P4", "--episodes", "1"]


@pytest.fixture(scope="module")
def evaluated(cf_model, tmp_path_factory):
    root = tmp_path_factory.mktemp("runs")
    runs = []
    for seed in (0, 1):
        run = root / f"cf-{seed}"
        args = ["--variant", "cf-intervene", "--cf-model", cf_model, "--seed", seed]
        assert invoke("cftrain", "sac", "--out", run, *args, *TRAIN).exit_code == 0
        r = invoke("cftrain", "eval", run, *EVAL)
        assert r.exit_code == 0, r.output
        runs.append(run)
    return runs


@pytest.mark.slow
def test_scores_hold_every_metric_for_the_protocols(evaluated):
    scores = json.loads((evaluated[0] / "eval/step-000000040/scores.json").read_text())
    assert scores["label"] == "cf-intervene"
    assert list(scores["protocols"]) == ["P0", "P4"]
    for s in scores["protocols"].values():
        assert set(s) == {
            *("full_integrated", "last", "last_integrated", "episodes"),
            *("changed_fraction", "torque_change", "inert"),
        }
        assert 0.0 <= s["full_integrated"]["mean"] <= 1.0
        # a SAC agent of 40 steps against the pretrained actor: it acts otherwise
        assert s["changed_fraction"] > 0.25 and not s["inert"]
    assert (evaluated[0] / "eval/step-000000040/scores.png").is_file()


@pytest.mark.slow
def test_report_aggregates_seeds(evaluated, tmp_path):
    r = invoke("cftrain", "report", *evaluated, "--out", tmp_path)
    assert r.exit_code == 0, r.output
    table = json.loads((tmp_path / "report.json").read_text())
    row = table["cf-intervene"]["P0"]
    values = [
        json.loads((run / "eval/step-000000040/scores.json").read_text())["protocols"]["P0"]
        for run in evaluated
    ]
    means = [v["full_integrated"]["mean"] for v in values]
    assert row["seeds"] == 2
    assert row["mean"] == pytest.approx(sum(means) / 2)
    assert row["changed_fraction"] == pytest.approx(
        np.median([v["changed_fraction"] for v in values])
    )
    assert "| cf-intervene | 2 | 0." in (tmp_path / "report.md").read_text()
    assert (tmp_path / "report.png").is_file()


def test_pretrained_actor_reference_row(tmp_path):
    r = invoke(
        "cftrain",
        "eval",
        "--actor",
        "pretrained",
        "--protocols",
        "P0",
        "--episodes",
        1,
        "--out",
        tmp_path,
    )
    assert r.exit_code == 0, r.output
    scores = json.loads((tmp_path / "scores.json").read_text())["protocols"]["P0"]
    assert scores["full_integrated"]["mean"] > 0.5  # the shipped actor solves the default task


def test_eval_bad_input(tmp_path):
    assert len(PROTOCOLS) == 12
    assert invoke("cftrain", "eval", tmp_path).exit_code == 2
    assert invoke("cftrain", "eval", "--actor", "pretrained", "--protocols", "P13").exit_code == 2
    assert invoke("cftrain", "eval").exit_code == 2
    assert invoke("cftrain", "report", tmp_path).exit_code == 2


@pytest.mark.slow
def test_episode_mode_runs_probe_a_twin_of_every_evaluation_episode(cf_model, tmp_path):
    run = tmp_path / "episode"
    args = ["--variant", "cf-intervene", "--cf-model", cf_model, "--rep-mode", "probe-privileged"]
    assert invoke("cftrain", "sac", "--out", run, *args, *TRAIN).exit_code == 0
    r = invoke("cftrain", "eval", run, *EVAL)
    assert r.exit_code == 0, r.output
    scores = json.loads((run / "eval/step-000000040/scores.json").read_text())
    assert scores["label"] == "cf-intervene probe-privileged (privileged)"
    assert list(scores["protocols"]) == ["P0", "P4"]
    assert scores["probe_start_deviation"] == 0.0  # the twin starts exactly where the episode does


@pytest.mark.slow
def test_eval_in_a_fresh_process(evaluated, tmp_path):
    """The command as a user runs it: nothing imported beforehand by other tests."""
    cmd = [sys.executable, "-m", "cftrain", "eval", str(evaluated[0]), "--protocols", "P0"]
    r = subprocess.run([*cmd, "--episodes", "1", "--out", str(tmp_path)], capture_output=True)
    assert r.returncode == 0, r.stderr.decode()[-2000:]
    assert list(json.loads((tmp_path / "scores.json").read_text())["protocols"]) == ["P0"]


def test_an_earlier_evaluation_is_kept_and_an_unwritable_output_refused_before_any_episode(
    tmp_path,
):
    from tests.cli import one_line_error

    args = ["eval", "--actor", "pretrained", "--protocols", "P0", "--episodes", 1]
    assert invoke("cftrain", *args, "--out", tmp_path).exit_code == 0
    before = (tmp_path / "scores.json").read_text()
    assert "--force" in one_line_error(invoke("cftrain", *args, "--out", tmp_path))
    assert (tmp_path / "scores.json").read_text() == before
    (tmp_path / "file").write_text("x")
    assert "is a file" in one_line_error(invoke("cftrain", *args, "--out", tmp_path / "file"))
    assert invoke("cftrain", *args, "--out", tmp_path, "--force").exit_code == 0


class _Stop(KeyboardInterrupt):
    """Ctrl-C during the second protocol."""


def _interrupted_after_first(cfg):
    """Progress moves per episode: with one episode per protocol, its second call comes in the
    second protocol, after the first was kept."""
    from cftrain.evaluation.output import run_eval as evaluate

    calls = []

    def stop(n):
        calls.append(n)
        if len(calls) == 2:
            raise _Stop

    with pytest.raises(_Stop):
        evaluate(cfg, progress=stop)
    assert calls == [1, 1]


@pytest.mark.slow
def test_an_interrupted_evaluation_keeps_finished_protocols_and_resumes_exactly(tmp_path):
    from cftrain.common.config import EvalConfig
    from cftrain.evaluation.output import run_eval as evaluate

    cfg = EvalConfig(actor="pretrained", protocols=("P0", "P5"), episodes=1, seed=4)
    whole = evaluate(EvalConfig(**{**cfg.__dict__, "out": tmp_path / "whole"})).scores
    from cftrain.evaluation.evaluate import evaluate as compute

    first = EvalConfig(**{**cfg.__dict__, "out": tmp_path / "pure", "protocols": ("P0",)})
    assert compute(first).scores == {"P0": whole["P0"]}  # computing alone writes nothing
    assert not (tmp_path / "pure").exists()

    out = tmp_path / "cut"
    cut = EvalConfig(**{**cfg.__dict__, "out": out})
    _interrupted_after_first(cut)
    assert not (out / "scores.json").exists()
    kept = json.loads((out / "scores.json.partial/P0.json").read_text())
    assert kept["result"] == whole["P0"]  # the finished protocol is on disk at once

    from tests.cli import one_line_error

    args = ["eval", "--actor", "pretrained", "--protocols", "P0,P5", "--seed", 4, "--out", out]
    assert "--resume" in one_line_error(invoke("cftrain", *args, "--episodes", 1))
    assert "other settings" in one_line_error(invoke("cftrain", *args, "--episodes", 2, "--resume"))
    r = invoke("cftrain", *args, "--episodes", 1, "--resume")
    assert r.exit_code == 0, r.output
    resumed = json.loads((out / "scores.json").read_text())
    assert resumed["protocols"] == whole  # bit for bit what an uninterrupted run gives
    assert not (out / "scores.json.partial").exists()
    # a finished evaluation resumed again is returned as it is
    assert invoke("cftrain", *args, "--episodes", 1, "--resume").exit_code == 0
    assert json.loads((out / "scores.json").read_text()) == resumed


@pytest.mark.slow
def test_an_evaluation_killed_by_sigkill_loses_only_the_protocol_it_was_in(tmp_path):
    from tests import cli

    out = tmp_path / "killed"
    cmd = [sys.executable, "-m", "cftrain", "eval", "--actor", "pretrained", "--out", str(out)]
    cmd += ["--protocols", "P0,P1,P2", "--episodes", "1"]
    first = out / "scores.json.partial/P0.json"
    cli.kill_when(cmd, first.exists, poll=0.05)
    assert first.exists(), "the first protocol was not kept"
    kept = json.loads(first.read_text())["result"]
    r = subprocess.run([*cmd, "--resume"], capture_output=True)
    assert r.returncode == 0, r.stderr.decode()[-2000:]
    scores = json.loads((out / "scores.json").read_text())["protocols"]
    assert list(scores) == ["P0", "P1", "P2"] and scores["P0"] == kept
