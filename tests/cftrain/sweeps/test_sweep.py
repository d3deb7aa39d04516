import json
import os
import signal
import subprocess
import sys
import time
from pathlib import Path

import pytest

from cfdata.base.errors import CfdataError, ConfigError
from cftrain.common.config import TrainConfig, Variant
from cftrain.common.runfolder import RunFolder
from cftrain.sweeps.config import dumps, load, parse
from cftrain.sweeps.sweep import is_finished, sweep

TINY = {
    "steps": 60,
    "checkpoint_every": 30,
    "episode_steps": 30,
    "sac": {"learning_starts": 20, "batch_size": 8, "buffer_size": 200},
}


def spec(out: Path, **extra) -> dict:
    return {
        "out": str(out),
        "seeds": [0],
        "base": TINY,
        "arms": {"none": {"variant": "no-intervene"}, "goals": {"variant": "intervene"}},
        "eval": {"protocols": ["P0"], "episodes": 1},
        **extra,
    }


def test_a_spec_is_a_grid_of_arms_by_seeds_over_the_base():
    cfg = parse(spec(Path("s"), seeds=[0, 2]))
    assert [t.name for t in cfg.trials] == ["none-s0", "none-s2", "goals-s0", "goals-s2"]
    trial = cfg.trials[3]
    assert trial.config.variant is Variant.INTERVENE and trial.config.seed == 2
    assert trial.config.steps == 60 and trial.config.sac.batch_size == 8
    assert trial.config.sac.gamma == TrainConfig().sac.gamma  # the rest: the defaults
    assert cfg.folder(trial) == Path("s/goals-s2")


@pytest.mark.parametrize(
    ("change", "message"),
    [
        ({"stepz": 5}, "unknown keys \\['stepz'\\]"),
        ({"arms": {}}, "at least one"),
        ({"arms": {"a b": {}}}, "arm names"),
        ({"seeds": [-1]}, "seeds must be"),
        ({"cpus_per_trial": 0}, "cpus_per_trial"),
        ({"base": {"steps": 0}}, "at least 1"),
        ({"base": {"sac": {"gama": 0.9}}}, "\\[base\\].sac: unknown keys"),
        ({"arms": {"x": {"variant": "nope"}}}, "\\[arms.x\\]"),
        ({"eval": {"protocols": ["P99"]}}, "unknown protocols"),
        ({"eval": {"episodez": 1}}, "\\[eval\\]: unknown keys"),
        ({"primary": {"arm": "none"}}, "arm, baseline and protocol"),
        ({"primary": {"arm": "x", "baseline": "none", "protocol": "c"}}, "arms the sweep"),
        ({"primary": {"arm": "goals", "baseline": "none", "protocol": "c"}}, "not evaluated"),
    ],
)
def test_a_bad_spec_is_one_config_error(change, message, tmp_path):
    with pytest.raises(ConfigError, match=message):
        parse({**spec(tmp_path), **change})


def test_a_primary_contrast_is_declared_in_the_config():
    data = spec(Path("s"), eval_confounders={"protocols": ["corner@block_mass=0.3:0.4"]})
    data["primary"] = {"arm": "goals", "baseline": "none", "protocol": "corner"}
    cfg = parse(data)
    assert (cfg.primary.arm, cfg.primary.baseline, cfg.primary.protocol) == (
        "goals",
        "none",
        "corner",
    )
    assert parse(spec(Path("s"))).primary is None


def test_a_bad_file_is_one_config_error(tmp_path):
    with pytest.raises(ConfigError, match="cannot read"):
        load(tmp_path / "missing.toml")
    (tmp_path / "bad.toml").write_text("out = [")
    with pytest.raises(ConfigError, match="not valid TOML"):
        load(tmp_path / "bad.toml")


def test_dumps_round_trips_through_tomllib(tmp_path):
    (tmp_path / "s.toml").write_text(dumps(spec(tmp_path / "out")))
    assert load(tmp_path / "s.toml") == parse(spec(tmp_path / "out"))


@pytest.mark.slow
def test_a_local_sweep_writes_plain_run_folders_evaluates_reports_and_skips_finished_trials(
    tmp_path,
):
    cfg = parse(spec(tmp_path / "sweep"))
    result = sweep(cfg)
    assert result.finished == result.ran == ("none-s0", "goals-s0")
    for trial in cfg.trials:
        run = RunFolder(cfg.folder(trial))
        # the run folder of a plain `cftrain sac` with the same config
        assert json.loads(run.config.read_text()) == trial.config.to_json()
        assert run.latest()[0] == 60
        assert (run.root / "eval/step-000000060/scores.json").is_file()
    report = json.loads((tmp_path / "sweep/report/report.json").read_text())
    assert len(report) == 2 and all("P0" in row for row in report.values())
    again = sweep(cfg)
    assert again.ran == () and again.finished == result.finished
    # another grid in the same folder is refused before anything runs
    other = parse(spec(tmp_path / "sweep", base={**TINY, "sac": {"learning_starts": 10}}))
    with pytest.raises(CfdataError, match="other settings"):
        sweep(other)


@pytest.mark.slow
def test_a_killed_sweep_resumes_on_ray_tune_and_keeps_what_it_finished(
    tmp_path, cluster, monkeypatch
):
    c, _ = cluster
    steps = {**TINY, "steps": 120}
    monkeypatch.chdir(tmp_path)  # a relative sweep folder means the same in every Tune trial
    (tmp_path / "s.toml").write_text(dumps(spec(Path("sweep"), base=steps)))
    cmd = [sys.executable, "-m", "cftrain", "sweep", "s.toml"]
    env = {**os.environ, "PYTHONPATH": str(Path(__file__).parents[3])}
    proc = subprocess.Popen(cmd, stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL, env=env)
    first = RunFolder(tmp_path / "sweep/none-s0")
    deadline = time.monotonic() + 300
    while first.latest() is None and proc.poll() is None and time.monotonic() < deadline:
        time.sleep(0.02)
    os.kill(proc.pid, signal.SIGKILL)
    proc.wait()
    step, folder = first.latest()
    assert step < 120
    kept = {p.name: p.read_bytes() for p in folder.iterdir()}
    cfg = load(Path("s.toml"))
    assert not any(is_finished(cfg, t) for t in cfg.trials)
    result = sweep(cfg, ray=c.address)
    assert set(result.ran) == set(result.finished) == {"none-s0", "goals-s0"}
    assert {p.name: p.read_bytes() for p in folder.iterdir()} == kept
    assert first.latest()[0] == 120
    assert [p.name for p in (tmp_path / "sweep/.tune").iterdir()] == ["run-1"]
    assert (tmp_path / "sweep/report/report.md").is_file()


def test_the_cli_gives_one_line_for_a_bad_spec(tmp_path):
    (tmp_path / "s.toml").write_text('out = "x"\nseeds = [0]\n')
    r = subprocess.run(
        [sys.executable, "-m", "cftrain", "sweep", str(tmp_path / "s.toml")],
        capture_output=True,
        text=True,
    )
    assert r.returncode == 2
    assert r.stderr.count("\n") + r.stdout.count("\n") == 1 and "[arms.NAME]" in r.stderr + r.stdout


@pytest.mark.slow
def test_a_trial_failing_on_bad_input_on_tune_is_one_error_and_not_retried(tmp_path, cluster):
    c, _ = cluster
    data = spec(tmp_path / "sweep")
    data["arms"] = {"cf": {"variant": "cf-intervene", "cf_model": str(tmp_path / "no-model")}}
    with pytest.raises(CfdataError, match="trial cf-s0 failed: .*no-model.* \\(1 of 1 failed\\)"):
        sweep(parse(data), ray=c.address)
    assert not (tmp_path / "sweep/cf-s0/checkpoints").exists()


def test_an_arm_without_rep_mode_gets_the_variants_default_as_on_the_command_line():
    data = spec(Path("s"))
    data["arms"] = {"cf": {"variant": "cf-intervene", "cf_model": "m"}}
    (trial,) = parse(data).trials
    assert trial.config.rep_mode == TrainConfig(variant=Variant.CF_INTERVENE).rep_mode


@pytest.mark.parametrize("form,alpha", [("target", 0.3), ("torque", 3.0)])
def test_an_arm_without_residual_alpha_gets_its_form_s_default(form, alpha):
    data = spec(Path("s"))
    data["arms"] = {"r": {"residual": True, "residual_form": form}}
    (trial,) = parse(data).trials
    assert trial.config.residual_alpha == alpha and trial.config.residual_form == form


def test_the_tune_callback_pickles_without_the_drivers_progress_bar():
    """Tune pickles its run config; the CLI's bar (with its locks) must stay in the driver."""
    import threading

    from ray import cloudpickle

    from cftrain.sweeps.ray_tune import Advance

    calls = []

    class Bar:
        lock = threading.RLock()  # as a rich progress bar holds

        def __call__(self, n):
            calls.append(n)

    callback = Advance(Bar())
    assert cloudpickle.loads(cloudpickle.dumps(callback)).progress is None
    callback.on_trial_complete(0, [], None)
    assert calls == [1]
