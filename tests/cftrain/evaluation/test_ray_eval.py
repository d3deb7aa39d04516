"""`cftrain eval --ray`: the protocols as tasks on a two-node cluster give exactly the local
scores for the same seed."""

import json

import pytest

from cftrain.common.config import EvalConfig
from cftrain.evaluation.output import run_eval

pytestmark = pytest.mark.slow


def test_eval_on_ray_equals_the_local_evaluation(cluster, tmp_path):
    c, _ = cluster
    cfg = dict(actor="pretrained", protocols=("P0", "P4"), episodes=2, seed=3)
    local = run_eval(EvalConfig(out=tmp_path / "local", **cfg))
    remote = run_eval(EvalConfig(out=tmp_path / "ray", ray=c.address, **cfg))
    assert remote.scores == local.scores
    written = json.loads((tmp_path / "ray/scores.json").read_text())
    assert list(written["protocols"]) == ["P0", "P4"]
