"""The value-of-information map: knobs, the cross-validated VoI and its verdict."""

import numpy as np
import pytest

from cftrain.knobs import STRIKE_STEPS, HoldStill, KnobActor
from cftrain.voi import Grid, cross_validated, knob_voi, monotone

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
    from cfdata.format.layout import LAYOUT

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
    from cftrain.voi import score_cell

    (protocol,) = Grid((0.1, 0.2), (0.5, 0.6)).protocols()
    out = score_cell("pushing", protocol, [3, 4], {"gain": [1.0, 2.0]}, horizon=20)
    assert set(out["scores"]) == {"hold", "pretrained", "gain=2"}
    assert all(len(v) == 2 for v in out["scores"].values())
    assert all(0.1 <= c["block_mass"] <= 0.2 for c in out["confounders"])
    again = score_cell("pushing", protocol, [3, 4], {"gain": [1.0, 2.0]}, horizon=20)
    assert again["scores"] == out["scores"]
