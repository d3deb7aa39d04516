import json
import os
import signal
import subprocess
import sys
import time
from dataclasses import replace

import numpy as np
import pytest
import torch

from cfmodels import checkpoint
from cfmodels.config import DEFAULT, preset
from cfmodels.errors import CheckpointError, DatasetError
from cfmodels.fitting import fit

TINY_FIT = dict(epochs=2, batch_size=4, val_fraction=0.25, holdout_fraction=0.25)


def test_training_lowers_the_loss(fit_file, tmp_path):
    cfg = preset("default", **{**TINY_FIT, "epochs": 8})
    history = fit([fit_file], cfg, tmp_path / "m").metrics["history"]
    assert history[-1]["train"]["loss"] < history[0]["train"]["loss"]
    assert history[-1]["train"]["d"] < history[0]["train"]["d"]


def test_output_folder_holds_model_metrics_plot_and_rep(fit_file, tmp_path):
    out = tmp_path / "m"
    m = fit([fit_file], preset("default", **TINY_FIT), out).metrics
    for key in (
        "val_mse",
        "copy_c_mse",
        "val_mse_moving",
        "copy_c_mse_moving",
        "per_dim_mse",
        "u_probe_r2",
        "u_probe_r2_random_init",
        "ab_stats_probe_r2",
        "ab_regressor_r2",
        "u_zero_mse_moving",
        "u_shuffled_mse_moving",
        "heldout",
    ):
        assert key in m, key
    assert set(m["u_probe_r2"]) == {"block_mass", "floor_friction"}
    assert m["data"] == json.loads((out / "metrics.json").read_text())["data"]
    assert m["data"]["train"] + m["data"]["val"] + m["data"]["heldout"] == 12
    assert m["heldout"]["triplets"] == 3 and m["data"]["holdout"] == "block_mass"
    assert (out / "curves.png").read_bytes()[:4] == b"\x89PNG"
    assert np.load(out / "causal_rep.npy").shape == (DEFAULT.model.hidden,)
    assert checkpoint.load_model(out).model.cfg.hidden == DEFAULT.model.hidden == 64


def _weights(folder):
    return checkpoint.read(folder / checkpoint.MODEL_FILE)["model"]


def test_same_seed_same_model_other_seed_other_model(fit_file, tmp_path):
    a = fit([fit_file], preset("paper", **TINY_FIT), tmp_path / "a").metrics
    b = fit([fit_file], preset("paper", **TINY_FIT), tmp_path / "b").metrics
    c = fit([fit_file], preset("paper", **TINY_FIT, seed=1), tmp_path / "c").metrics
    wa, wb, wc = (_weights(tmp_path / n) for n in "abc")
    assert all(torch.equal(wa[k], wb[k]) for k in wa)
    assert not all(torch.equal(wa[k], wc[k]) for k in wa)
    assert a["val_mse"] == b["val_mse"] != c["val_mse"]


@pytest.mark.slow
def test_resume_equals_an_uninterrupted_run(fit_file, tmp_path):
    cfg = preset("default", **{**TINY_FIT, "epochs": 3})
    straight = fit([fit_file], cfg, tmp_path / "straight")
    fit([fit_file], replace(cfg, epochs=1), tmp_path / "resumed")
    resumed = fit([fit_file], cfg, tmp_path / "resumed", resume=True)
    assert resumed.epochs_run == 2
    assert [h["train"] for h in resumed.metrics["history"]] == [
        h["train"] for h in straight.metrics["history"]
    ]
    ws, wr = _weights(tmp_path / "straight"), _weights(tmp_path / "resumed")
    assert all(torch.equal(ws[k], wr[k]) for k in ws)


def test_an_existing_fit_is_never_overwritten_silently(fit_file, tmp_path):
    cfg = preset("paper", **{**TINY_FIT, "epochs": 1})
    fit([fit_file], cfg, tmp_path / "m")
    with pytest.raises(CheckpointError, match="--resume"):
        fit([fit_file], cfg, tmp_path / "m")
    with pytest.raises(CheckpointError, match="another config"):
        fit([fit_file], replace(cfg, lr=0.1), tmp_path / "m", resume=True)
    with pytest.raises(CheckpointError, match="nothing to resume"):
        fit([fit_file], cfg, tmp_path / "new", resume=True)
    before = (tmp_path / "m/model.pt").read_bytes()
    assert fit([fit_file], cfg, tmp_path / "m", force=True).epochs_run == 1
    # --force keeps the fit it replaces beside it, as `cftrain sac --force` keeps a run
    assert (tmp_path / "m.replaced-1/model.pt").read_bytes() == before
    with pytest.raises(DatasetError):  # bad input after --force: nothing moved
        fit([tmp_path / "none*.mcap"], cfg, tmp_path / "m", force=True)
    assert not (tmp_path / "m.replaced-2").exists() and (tmp_path / "m/model.pt").is_file()


@pytest.mark.slow
def test_a_killed_fit_keeps_its_finished_epochs_and_resumes(fit_file, tmp_path):
    out = tmp_path / "m"
    cmd = [sys.executable, "-m", "cfmodels", "fit", str(fit_file), "--out", str(out)]
    cmd += ["--batch-size", "4", "--val-fraction", "0.25", "--holdout-fraction", "0.25"]
    proc = subprocess.Popen([*cmd, "--epochs", "100000"], env=os.environ.copy())
    state = out / checkpoint.STATE_FILE
    deadline = time.time() + 120
    while not state.exists() and time.time() < deadline:
        time.sleep(0.05)
    time.sleep(0.3)
    proc.send_signal(signal.SIGKILL)
    proc.wait()
    done = int(checkpoint.read(state)["epoch"])
    assert done >= 1
    run = subprocess.run([*cmd, "--epochs", str(done + 1), "--resume"], capture_output=True)
    assert run.returncode == 0, run.stderr.decode()
    assert json.loads((out / "metrics.json").read_text())["epochs"] == done + 1


@pytest.mark.slow
def test_a_fit_can_start_from_another_models_weights(fit_file, tmp_path):
    cfg = preset("default", **{**TINY_FIT, "epochs": 6})
    first = fit([fit_file], cfg, tmp_path / "first")
    fresh = fit([fit_file], replace(cfg, epochs=1), tmp_path / "fresh").metrics["history"][0]
    warm = fit([fit_file], replace(cfg, epochs=1), tmp_path / "warm", init=first.out)
    assert warm.metrics["history"][0]["train"]["d"] < fresh["train"]["d"]
    with pytest.raises(CheckpointError, match="another architecture"):
        fit([fit_file], preset("paper", **TINY_FIT), tmp_path / "other", init=first.out)


def _strict(text: str):
    def refuse(name):
        raise ValueError(f"non-standard JSON constant {name}")

    return json.loads(text, parse_constant=refuse)


def test_metrics_json_is_strict_json_with_null_for_nan(fit_file, tmp_path):
    from cfmodels.fitting import write_outputs

    out = tmp_path / "m"
    out.mkdir()
    write_outputs(out, {"u_probe_r2": {"block_mass": float("nan")}, "history": []}, np.zeros(4))
    assert _strict((out / "metrics.json").read_text()) == {
        "u_probe_r2": {"block_mass": None},
        "history": [],
    }
    fitted = fit([fit_file], preset("default", **TINY_FIT), tmp_path / "f").out
    metrics = _strict((fitted / "metrics.json").read_text())
    assert "unique AB window" in metrics["data"]["split"]
