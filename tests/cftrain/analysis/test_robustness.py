"""The robustness report from run folders: paired differences over the same episodes."""

import json
from pathlib import Path

import numpy as np
import pytest

from cfdata.base.errors import ConfigError
from cftrain.analysis.robustness import Contrast, analyse, collect, markdown, write_report
from cftrain.evaluation.protocols import ConfounderEvalConfig, ConfounderProtocol


def _run(root, arm, seed, corner, p0, p_episodes=2, changed=None):
    run = root / f"{arm}-s{seed}"
    ev = run / "eval/step-000000010"
    ev.mkdir(parents=True)
    episodes = [{"full_integrated": v, "seed": k} for k, v in enumerate(corner)]
    protocol = {"ranges": [], "episodes": episodes}
    if changed is not None:
        protocol["changed_fraction"] = changed
    (ev / "confounder_scores.json").write_text(json.dumps({"protocols": {"corner": protocol}}))
    protocols = {"P0": {"full_integrated": {"mean": p0, "std": 0.0}, "episodes": p_episodes}}
    (ev / "scores.json").write_text(json.dumps({"protocols": protocols}))
    return run


def test_an_arm_that_gains_on_every_paired_episode_shows_a_difference_excluding_zero(tmp_path):
    rng = np.random.default_rng(0)
    runs = []
    hard = rng.uniform(0.1, 0.9, size=12)  # the same episodes for every seed and arm
    for seed in range(3):
        runs.append(_run(tmp_path, "none", seed, hard, 0.95))
        runs.append(_run(tmp_path, "oracle", seed, hard + 0.05, 0.96))
    result = analyse(collect(runs))
    corner = result["confounders"]["corner"]
    assert corner["oracle"]["episodes"] == 12 and corner["oracle"]["seeds"] == 3
    diff = corner["oracle"]["minus_none"]
    assert diff["mean"] == pytest.approx(0.05) and diff["excludes_zero"] and diff["star"]
    p0 = result["protocols"]["P0"]["oracle"]["minus_none"]
    assert p0["mean"] == pytest.approx(0.01) and p0["excludes_zero"]
    assert not p0["star"]  # 2 episodes per seed: never starred
    md = markdown(result)
    assert "### Confounder protocols" in md and "0.050 [0.050, 0.050] p_holm=0.00 *" in md
    write_report(runs, tmp_path / "report")
    assert (tmp_path / "report/robustness.md").read_text() == md
    assert json.loads((tmp_path / "report/robustness.json").read_text())["baseline"] == "none"


def test_every_arm_reports_its_changed_fraction_and_an_inert_one_is_named(tmp_path):
    runs = [_run(tmp_path, "none", s, [0.5, 0.6], 0.9, changed=c) for s, c in ((0, 0.1), (1, 0.2))]
    runs.append(_run(tmp_path, "oracle", 0, [0.5, 0.6], 0.9, changed=0.8))
    runs.append(_run(tmp_path, "old", 0, [0.5, 0.6], 0.9))  # evaluated before the check
    result = analyse(collect(runs))
    assert result["changed"] == pytest.approx({"none": 0.15, "oracle": 0.8})
    md = markdown(result)
    assert "`none` 0.150 (**inert**), `oracle` 0.800." in md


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


def test_contrasts_other_than_the_primary_are_holm_adjusted(tmp_path):
    rng = np.random.default_rng(3)
    runs = []
    hard = rng.uniform(0.1, 0.9, size=12)
    for seed in range(3):
        runs.append(_run(tmp_path, "none", seed, hard, 0.95, p_episodes=20))
        runs.append(_run(tmp_path, "oracle", seed, hard + rng.normal(0.02, 0.05, 12), 0.95))
        runs.append(_run(tmp_path, "online", seed, hard + rng.normal(0.02, 0.05, 12), 0.95))
    primary = Contrast("oracle", "none", "corner")
    result = analyse(collect(runs), primary=primary)
    corner = result["confounders"]["corner"]
    assert corner["oracle"]["minus_none"]["primary"]
    assert "p_holm" not in corner["oracle"]["minus_none"]
    online = corner["online"]["minus_none"]
    assert online["p_holm"] >= online["p"]  # adjusted over the family of the others
    assert result["contrasts"] == 3  # online on the corner, online and oracle on P0
    md = markdown(result)
    assert "Primary contrast (declared before the run): `oracle` minus `none`" in md
    assert "(primary, p=" in md


def test_a_reference_row_is_compared_with_the_baseline_mean_and_the_floor_with_nothing(tmp_path):
    runs = [_run(tmp_path, "none", s, np.full(12, 0.5 + 0.1 * s), 0.9) for s in range(3)]
    runs.append(_run(tmp_path, "pretrained", 0, np.full(12, 0.65), 0.9))
    runs.append(_run(tmp_path, "hold", 0, np.full(12, 0.2), 0.1))
    corner = analyse(collect(runs))["confounders"]["corner"]
    assert corner["pretrained"]["minus_none"]["mean"] == pytest.approx(0.65 - 0.6)
    assert corner["hold"]["mean"] == pytest.approx(0.2) and "minus_none" not in corner["hold"]


def test_a_primary_contrast_is_read_strictly():
    assert Contrast.from_json({"arm": "a", "baseline": "b", "protocol": "c"}).arm == "a"
    with pytest.raises(ConfigError, match="arm, baseline and protocol"):
        Contrast.from_json({"arm": "a", "baseline": "b"})


def test_a_primary_not_in_the_results_is_said_and_mismatched_episodes_are_one_line(tmp_path):
    runs = [_run(tmp_path, "none", s, np.full(12, 0.5), 0.9) for s in range(2)]
    runs.append(_run(tmp_path, "online", 0, np.full(12, 0.6), 0.9))
    result = analyse(collect(runs), primary=Contrast("oracle", "none", "corner"))
    assert not result["primary_found"] and "not in these results yet" in markdown(result)
    one = analyse(collect(runs[:1] + runs[2:]), primary=Contrast("online", "none", "P0"))
    assert one["primary_found"] and "(primary)" in markdown(one)  # one value each: no p
    runs.append(_run(tmp_path / "more", "online", 1, np.full(20, 0.6), 0.9))
    with pytest.raises(ConfigError, match="different episodes"):
        analyse(collect(runs))
