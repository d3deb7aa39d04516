import json

import numpy as np
import torch
from typer.testing import CliRunner

from cftrain.cli import app
from tests.cli import one_line_error


def test_tasks_reports_the_papers_reward_weights():
    r = CliRunner().invoke(app, ["tasks", "--json"])
    assert r.exit_code == 0
    data = json.loads(r.output)
    assert data["pushing"]["dense_reward_weights"] == [750.0, 250.0, 0.0]
    assert data["picking"]["skip_frame"] == 3


FAST = ["--steps", "60", "--learning-starts", "30", "--batch-size", "8", "--checkpoint-every", "30"]


def test_sac_trains_and_refuses_bad_input(cf_model, picking_cf_model, stacking2_cf_model, tmp_path):
    run = tmp_path / "run"
    r = CliRunner().invoke(app, ["sac", "--out", str(run), *FAST])
    assert r.exit_code == 0, r.output
    assert "60 steps" in r.output
    again = CliRunner().invoke(app, ["sac", "--out", str(run), *FAST])
    assert "--resume" in one_line_error(again)
    other = CliRunner().invoke(app, ["sac", "--out", str(run), "--seed", "3", "--resume", *FAST])
    assert "different run" in one_line_error(other)

    def fails(*args):
        return one_line_error(
            CliRunner().invoke(app, ["sac", "--out", str(tmp_path / "bad"), *FAST, *args])
        )

    assert "needs --cf-model" in fails("--variant", "cf-intervene")
    assert "another task" in fails("--variant", "transfer", "--cf-model", str(cf_model))
    assert "no such checkpoint" in fails("--variant", "cf-intervene", "--cf-model", str(tmp_path))
    wrong = tmp_path / "wrong"
    wrong.mkdir()
    for name in ("model.pt", "config.json"):
        (wrong / name).write_bytes((cf_model / name).read_bytes())
    np.save(wrong / "causal_rep.npy", np.zeros(7, np.float32))
    assert "shape (7,)" in fails("--variant", "cf-intervene", "--cf-model", str(wrong))
    obj = torch.load(cf_model / "model.pt", weights_only=True)
    obj["layout"] = json.dumps({"variables": [], "dim": 73})
    torch.save(obj, wrong / "model.pt")
    assert "does not match the model" in fails(
        "--variant", "cf-intervene", "--cf-model", str(wrong)
    )
    assert "another observation layout" in fails(
        "--variant", "transfer", "--cf-model", str(stacking2_cf_model)
    )
    assert not (tmp_path / "bad").exists()
    r = CliRunner().invoke(app, ["sac", "--variant", "sideways"])
    assert r.exit_code == 2 and "sideways" in r.output
