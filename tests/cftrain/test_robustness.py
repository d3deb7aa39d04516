"""The robustness report from run folders: paired differences over the same episodes."""

import json
from pathlib import Path

import numpy as np
import pytest

from cfdata.errors import ConfigError
from cftrain.protocols import ConfounderEvalConfig, ConfounderProtocol
from cftrain.robustness import analyse, collect, markdown, write_report


def _run(root, arm, seed, corner, p0):
    run = root / f"{arm}-s{seed}"
    ev = run / "eval/step-000000010"
    ev.mkdir(parents=True)
    episodes = [{"full_integrated": v, "seed": k} for k, v in enumerate(corner)]
    (ev / "confounder_scores.json").write_text(
        json.dumps({"protocols": {"corner": {"ranges": [], "episodes": episodes}}})
    )
    protocols = {"P0": {"full_integrated": {"mean": p0, "std": 0.0}}}
    (ev / "scores.json").write_text(json.dumps({"protocols": protocols}))
    return run


def test_an_arm_that_gains_on_every_paired_episode_shows_a_difference_excluding_zero(tmp_path):
    rng = np.random.default_rng(0)
    runs = []
    for seed in range(3):
        hard = rng.uniform(0.1, 0.9, size=12)  # the same episodes for both arms
        runs.append(_run(tmp_path, "none", seed, hard, 0.95))
        runs.append(_run(tmp_path, "oracle", seed, hard + 0.05, 0.96))
    result = analyse(collect(runs))
    corner = result["confounders"]["corner"]
    assert corner["oracle"]["episodes"] == 12 and corner["oracle"]["seeds"] == 3
    diff = corner["oracle"]["minus_none"]
    assert diff["mean"] == pytest.approx(0.05) and diff["excludes_zero"]
    assert result["protocols"]["P0"]["oracle"]["minus_none"]["mean"] == pytest.approx(0.01)
    md = markdown(result)
    assert "### Confounder protocols" in md and "0.050 [0.050, 0.050] *" in md
    write_report(runs, tmp_path / "report")
    assert (tmp_path / "report/robustness.md").read_text() == md
    assert json.loads((tmp_path / "report/robustness.json").read_text())["baseline"] == "none"


def test_run_folders_must_be_named_by_arm_and_seed(tmp_path):
    (tmp_path / "whatever").mkdir()
    with pytest.raises(ConfigError, match="ARM-sSEED"):
        collect([tmp_path / "whatever"])


def test_protocols_parse_with_a_held_out_corner():
    p = ConfounderProtocol.parse(
        "in@block_mass=0.015:0.4,floor_friction=0.3:1.2!block_mass=0.3:0.4"
    )
    assert p.name == "in" and len(p.ranges) == 2 and len(p.exclude) == 1
    assert p.excluded({"block_mass": (0.35,), "floor_friction": (0.5,)})
    assert not p.excluded({"block_mass": (0.2,), "floor_friction": (0.5,)})
    with pytest.raises(ConfigError, match="NAME@RANGES"):
        ConfounderProtocol.parse("block_mass=0.1:0.2")
    with pytest.raises(ConfigError, match="repeat"):
        ConfounderEvalConfig(run=Path("run"), protocols=(p, p)).validate()
