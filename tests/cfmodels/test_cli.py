import json

import numpy as np
import pytest
import torch

from cfmodels.config import DEFAULT
from tests.cli import invoke, one_line_error

SPLIT = ["--batch-size", 4, "--val-fraction", 0.25, "--holdout-fraction", 0.25]
FAST = ["--epochs", 2, *SPLIT]


def test_layout_lists_every_variable_with_its_range():
    r = invoke("cfmodels", "layout", "--json")
    assert r.exit_code == 0
    data = json.loads(r.output)
    assert data["dim"] == 56
    assert ["tool_block.cartesian_position", 32, 35] in data["variables"]
    assert " 49- 51  goal_block.cartesian_position" in invoke("cfmodels", "layout").output


@pytest.fixture(scope="module")
def model_dir(fit_file, tmp_path_factory):
    out = tmp_path_factory.mktemp("cli") / "model"
    r = invoke(
        "cfmodels", "fit", str(fit_file.parent / "fit*.mcap"), "--out", out, "--seed", "1", *FAST
    )
    assert r.exit_code == 0, r.output
    assert "val_mse_moving" in r.output and "u_probe_r2" in r.output
    return out


def test_fit_then_eval_and_rep(model_dir, fit_file, tmp_path):
    r = invoke("cfmodels", "eval", fit_file, "--model", model_dir, "--json")
    assert r.exit_code == 0, r.output
    metrics = json.loads(r.output)
    assert metrics["triplets"] == 12 and metrics["copy_c_mse_moving"] > 0
    assert "u_probe_r2_cv" in metrics
    assert "copy-C" in invoke("cfmodels", "eval", fit_file, "--model", model_dir).output
    out = tmp_path / "reps.npy"
    r = invoke("cfmodels", "rep", fit_file, "--model", model_dir, "--out", out)
    assert r.exit_code == 0, r.output
    assert np.load(out).shape == (12, DEFAULT.model.hidden)
    assert invoke("cfmodels", "rep", fit_file, "--model", model_dir, "--out", out).exit_code == 2
    table = tmp_path / "reps.parquet"
    assert invoke("cfmodels", "rep", fit_file, "--model", model_dir, "--out", table).exit_code == 0
    import pyarrow.parquet as pq

    rows = pq.read_table(table)
    np.testing.assert_array_equal(np.stack(rows["u"].to_numpy(zero_copy_only=False)), np.load(out))
    from cfdata.format.reader import open_recording

    assert rows["triplet"].to_pylist() == [t.index for t in open_recording(fit_file).triplets()]
    assert set(rows["recording"].to_pylist()) == {fit_file.name}
    assert (
        ".parquet"
        in invoke("cfmodels", "rep", fit_file, "--model", model_dir, "--out", "r.txt").output
    )


def test_fit_resume_through_the_cli(model_dir, fit_file):
    r = invoke("cfmodels", "fit", fit_file, "--out", model_dir, "--seed", "1", *FAST)
    assert r.exit_code == 2 and "--resume" in r.output
    r = invoke(
        "cfmodels",
        "fit",
        fit_file,
        "--out",
        model_dir,
        "--seed",
        1,
        "--resume",
        "--epochs",
        3,
        *SPLIT,
    )
    assert r.exit_code == 0, r.output
    metrics = json.loads((model_dir / "metrics.json").read_text())
    assert metrics["epochs"] == 3
    assert "warning: only" in r.output and "validation triplets" in metrics["warnings"][0]


def test_bad_input_gives_one_line_and_exit_2(
    model_dir, fit_file, plain_file, picking_file, tmp_path
):
    assert "no recordings match" in one_line_error(
        invoke("cfmodels", "fit", tmp_path / "*.mcap", "--out", tmp_path / "m")
    )
    assert "no triplets" in one_line_error(
        invoke("cfmodels", "fit", plain_file, "--out", tmp_path / "m")
    )
    assert "mix tasks" in one_line_error(
        invoke("cfmodels", "fit", fit_file, picking_file, "--out", tmp_path / "m")
    )
    assert "no such model" in one_line_error(
        invoke("cfmodels", "eval", fit_file, "--model", tmp_path / "none")
    )
    bad = tmp_path / "bad"
    bad.mkdir()
    (bad / "model.pt").write_bytes(b"not a checkpoint")
    assert "corrupt" in one_line_error(invoke("cfmodels", "eval", fit_file, "--model", bad))
    assert "corrupt" in one_line_error(
        invoke("cfmodels", "rep", fit_file, "--model", bad, "--out", tmp_path / "r.npy")
    )
    broken = tmp_path / "broken.mcap"
    broken.write_bytes(b"\x89MCAP0\r\n garbage")
    assert one_line_error(invoke("cfmodels", "eval", broken, "--model", model_dir))
    if not torch.cuda.is_available():
        r = invoke("cfmodels", "fit", fit_file, "--device", "cuda", "--out", tmp_path / "m")
        assert "CUDA is not available" in one_line_error(r)
    assert not (tmp_path / "m").exists()


def test_rep_reports_its_progress_over_every_triplet(model_dir, fit_file, tmp_path):
    from cfmodels.rep import export_representations

    seen: dict[str, list[int]] = {"start": [], "step": []}
    u = export_representations(
        [fit_file],
        model_dir,
        tmp_path / "u.npy",
        on_start=seen["start"].append,
        progress=seen["step"].append,
    )
    assert seen["start"] == [len(u)] == [sum(seen["step"])]
