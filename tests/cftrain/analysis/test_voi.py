"""The value-of-information map: knobs, the cross-validated VoI, its verdict, the instrument's
power on real residuals and the positive control on the real simulator."""

import json
from pathlib import Path

import numpy as np
import pytest

from cftrain.analysis.voi import (
    Grid,
    actor_key,
    cross_validated,
    detection_rate,
    knob_voi,
    monotone,
    planted,
    residuals,
    shuffled_cells,
)
from cftrain.common.knobs import STRIKE_STEPS, HoldStill, KnobActor

EPISODES = Path(__file__).parents[3] / "docs/results/voi/episodes.json"

GRID = Grid((0.0, 1.0, 2.0, 3.0), (0.0, 1.0, 2.0, 3.0))


def _scores(effect: float, noise: float = 0.05, episodes: int = 20, seed: int = 0):
    """(9, 3, E): value k is best in the cells of mass row k when ``effect`` > 0."""
    rng = np.random.default_rng(seed)
    episode = rng.uniform(0.3, 0.7, (9, 1, episodes))  # shared by every value: paired
    best = np.repeat(np.arange(3), 3)  # mass-major cells: row m has best value m
    bonus = effect * (np.arange(3)[None, :] == best[:, None])
    return episode + bonus[:, :, None] + rng.normal(0, noise, (9, 3, episodes))


def test_a_knob_whose_best_value_follows_mass_has_value():
    r = knob_voi([0.5, 1.0, 2.0], _scores(0.1), GRID)
    assert r["voi"] == pytest.approx(0.1 * 2 / 3, abs=0.02)  # 2 of 3 rows lose 0.1 to one value
    assert r["ci95"][0] > 0 and r["has_value"] and r["monotone"]["mass"]
    assert r["best_per_cell"] == [0.5] * 3 + [1.0] * 3 + [2.0] * 3


def test_noise_alone_has_no_value_and_the_in_sample_figure_is_biased_up():
    r = knob_voi([0.5, 1.0, 2.0], _scores(0.0, noise=0.1), GRID)
    assert not r["has_value"]
    assert r["ci95"][0] <= 0 < r["in_sample"]
    assert abs(r["voi"]) < 0.02


def test_a_small_effect_below_the_bar_is_not_value():
    r = knob_voi([0.5, 1.0, 2.0], _scores(0.03, noise=0.01), GRID)
    assert r["ci95"][0] > 0 and r["voi"] < 0.04 and not r["has_value"]


def test_monotone_needs_one_direction():
    assert monotone(np.array([[1, 1, 1], [2, 2, 2], [3, 3, 3]]))["mass"]
    assert not monotone(np.array([[1, 3, 1], [2, 2, 2], [3, 1, 3]]))["mass"]
    assert not monotone(np.ones((3, 3)))["mass"]
    assert monotone(np.array([[1, 2, 3]] * 3))["friction"]


def test_cross_validation_needs_enough_episodes():
    with pytest.raises(ValueError, match="at least 4"):
        cross_validated(np.zeros((9, 3, 3)))


class _Fixed:
    def act(self, obs):
        return np.full(9, 0.5, np.float32)


def test_knobs_adjust_the_actor_and_value_1_is_the_actor_itself():
    from cfdata.data.layout import LAYOUT

    obs = np.zeros(LAYOUT.dim, np.float32)
    obs[LAYOUT.slice("robot.joint_positions")] = 0.1
    assert np.allclose(KnobActor(_Fixed(), "gain", 1.0).act(obs), 0.5)
    assert np.allclose(KnobActor(_Fixed(), "gain", 2.0).act(obs), 0.1 + 2 * 0.4)
    assert np.allclose(KnobActor(_Fixed(), "scale", 1.2).act(obs), 0.6)
    strike = KnobActor(_Fixed(), "strike", 2.0)
    strike.begin(obs, {})
    early = [strike.act(obs)[0] for _ in range(STRIKE_STEPS)]
    assert np.allclose(early, 0.9) and np.isclose(strike.act(obs)[0], 0.5)
    strike.begin(obs, {})
    assert np.isclose(strike.act(obs)[0], 0.9)  # a new episode strikes again
    assert np.allclose(HoldStill().act(obs), 0.1)
    with pytest.raises(ValueError, match="unknown knob"):
        KnobActor(_Fixed(), "twist", 1.0)


def test_a_cell_scores_every_actor_on_the_same_episodes():
    """The real simulator, 2 episodes of 20 steps."""
    from cftrain.analysis.voi import score_cell

    (protocol,) = Grid((0.1, 0.2), (0.5, 0.6)).protocols()
    out = score_cell("pushing", protocol, [3, 4], {"gain": [1.0, 2.0]}, horizon=20)
    assert set(out["scores"]) == {"hold", "pretrained", "gain=2"}
    assert all(len(v) == 2 for v in out["scores"].values())
    assert all(0.1 <= c["block_mass"] <= 0.2 for c in out["confounders"])
    again = score_cell("pushing", protocol, [3, 4], {"gain": [1.0, 2.0]}, horizon=20)
    assert again["scores"] == out["scores"]
    assert set(out["changed"]) == {"gain=2"} and len(out["changed"]["gain=2"]) == 2


def test_shuffling_the_cells_keeps_each_episode_s_pairs_and_removes_the_value():
    scores = _scores(0.1)
    mixed = shuffled_cells(scores, np.random.default_rng(0))
    rows = lambda x: sorted(map(tuple, np.moveaxis(x, 1, 2).reshape(-1, 3).round(12)))  # noqa: E731
    assert rows(mixed) == rows(scores)  # the same episodes, each with its 3 paired scores
    assert cross_validated(scores)["voi"] > 0.05
    assert abs(cross_validated(mixed)["voi"]) < 0.02


@pytest.mark.parametrize("shape", [(3, 3), (1, 3)])
def test_a_planted_table_has_the_voi_it_claims(shape):
    table = planted(np.zeros((shape[0] * shape[1], 5, 8)), 0.06, shape, np.random.default_rng(0))
    grid = Grid(tuple(range(shape[0] + 1)), tuple(range(shape[1] + 1)))
    r = knob_voi(list(range(5)), table, grid)
    assert r["in_sample"] == pytest.approx(0.06) and r["voi"] == pytest.approx(0.06)
    assert r["monotone"]["mass" if shape[0] > 1 else "friction"]


def test_on_the_map_s_real_residuals_a_true_voi_of_006_is_found_and_0_is_not():
    """The pushing scale knob's episodes (the widest interval of the map), 100 simulations."""
    episodes = json.loads(EPISODES.read_text())["pushing"]
    values = [0.8, 0.9, 1.0, 1.1, 1.2]
    scores = np.array(
        [[c["scores"][actor_key("scale", v)] for v in values] for c in episodes.values()]
    )
    grid = Grid((0.015, 0.1, 0.25, 0.4), (0.3, 0.6, 0.9, 1.2))
    noise = residuals(scores)
    assert detection_rate(noise, 0.06, grid) >= 0.95
    assert detection_rate(noise, 0.0, grid) <= 0.05


def test_an_inert_knob_is_reported_inert_never_no_value():
    values, table = [0.5, 1.0, 2.0], _scores(0.0, noise=0.1)
    nan = np.full((9, 1, 20), np.nan)
    barely = np.concatenate([np.full((9, 1, 20), 0.01), nan, np.full((9, 1, 20), 0.02)], axis=1)
    r = knob_voi(values, table, GRID, changed=barely)
    assert r["changed_per_value"] == [0.01, None, 0.02] and r["changed_fraction"] == 0.02
    assert r["verdict"] == "inert"
    acting = np.concatenate([np.full((9, 1, 20), 0.9), nan, np.full((9, 1, 20), 0.6)], axis=1)
    assert knob_voi(values, table, GRID, changed=acting)["verdict"] == "no value"
    assert knob_voi(values, _scores(0.1), GRID, changed=acting)["verdict"] == "has value"
    assert knob_voi(values, table, GRID)["verdict"] is None  # not measured: no verdict


def test_a_kick_slides_the_block_as_its_friction_says_and_its_best_speed_moves_with_it():
    """The positive control on the real simulator: 2 episodes per friction, 80 steps."""
    from cftrain.analysis.kick import KickWorld, best_speed, run_kick

    slow, fast = 0.28, 0.46
    score = {}
    for low, high in [(0.07, 0.09), (0.2, 0.24)]:
        (protocol,) = Grid((0.05, 0.1), (low, high)).protocols()
        world = KickWorld(protocol)
        try:
            with pytest.raises(ValueError, match="outside"):
                world.kick(world.speed_bound() + 0.1, 0.0)
            rows = {v: [run_kick(world, v, s, steps=80) for s in (1, 2)] for v in (slow, fast)}
            assert not world.base.view().touching("tool_block")
        finally:
            world.close()
        for v, runs in rows.items():
            for r in runs:
                mu = r["confounders"]["floor_friction"]
                assert r["speed_held"] == pytest.approx(v, abs=1e-6)
                if v**2 / (2 * mu * 9.81) < 0.1:  # short of the arena's wall
                    assert r["slide"] == pytest.approx(v**2 / (2 * mu * 9.81), rel=0.1)
        score[low] = {v: np.mean([r["full_integrated"] for r in runs]) for v, runs in rows.items()}
    assert score[0.07][slow] > score[0.07][fast] and score[0.2][fast] > score[0.2][slow]
    assert best_speed(0.08) < best_speed(0.22)


def test_the_interval_is_as_wide_as_the_figure_s_spread_on_an_acting_knob_s_noise():
    """60 planted tables (VoI 0.06) on the effort knob's real residuals: the half-width / 1.96
    of the interval against the spread of the cross-validated figure over the tables."""
    cells = json.loads((EPISODES.parent / "cells.json").read_text())["pushing"]
    values = [0.25, 0.5, 0.75, 1.0]
    scores = np.array(
        [
            [
                c["reference" if v == 1 else "effort"]["scores"][actor_key("effort", v)]
                for v in values
            ]
            for c in cells.values()
        ]
    )
    grid, rng = Grid((0.015, 0.1, 0.25, 0.4), (0.3, 0.6, 0.9, 1.2)), np.random.default_rng(0)
    runs = [
        cross_validated(planted(residuals(scores), 0.06, grid.shape, rng), i) for i in range(60)
    ]
    point = np.array([r["voi"] for r in runs])
    lo, hi = np.array([r["ci95"] for r in runs]).T
    assert 0.7 < np.mean(hi - lo) / 3.92 / point.std() < 1.4
    assert np.mean((lo <= point.mean()) & (point.mean() <= hi)) >= 0.9


def test_the_interval_holds_the_figure_when_one_value_is_best_everywhere():
    """A knob whose first value wins every cell by far (the delay knob's map): the duplicated
    episodes of the bootstrap's replicates make the choice noisier and pull them below the
    figure, so that their percentiles (-0.030 to -0.008 here) miss the figure (-0.004) and say
    the knob's VoI is below 0; placed on the figure, the interval spans 0, as a knob without
    value should."""
    rng = np.random.default_rng(3)
    episode = rng.uniform(0.2, 0.8, (9, 1, 20))
    scores = episode + np.array([0.0, -0.1, -0.12, -0.13])[None, :, None]
    scores = scores + rng.normal(0, 0.15, (9, 4, 20))
    r = cross_validated(scores, 0)
    assert r["ci95"][0] < 0 < r["ci95"][1] and r["ci95"][1] - r["ci95"][0] < 0.05
