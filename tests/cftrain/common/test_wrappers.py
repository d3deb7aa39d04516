import numpy as np
import pytest

from cfdata.base.errors import ConfigError
from cfdata.data.interventions import current_value
from cfdata.data.layout import LAYOUT
from cfdata.sim.actors import PretrainedActor
from cfdata.sim.env import CausalWorldEnv
from cfdata.sim.ranges import parse_ranges
from cftrain.common.wrappers import (
    EpisodeRepresentation,
    LatchedConfounders,
    NewGoalEveryReset,
    RepresentationObservation,
)

GOAL = LAYOUT.slice("goal_block.cartesian_position")
WIDE = parse_ranges("block_mass=0.015:0.4,floor_friction=0.3:1.2")


def test_representation_is_appended_exactly():
    rep = np.arange(5, dtype=np.float32) / 7
    env = RepresentationObservation(CausalWorldEnv(seed=0), rep)
    obs, _ = env.reset()
    assert obs.shape == (LAYOUT.dim + 5,) == env.observation_space.shape
    assert np.array_equal(obs[LAYOUT.dim :], rep)
    step_obs, *_ = env.step(env.action_space.sample())
    assert np.array_equal(step_obs[LAYOUT.dim :], rep)
    env.set_representation(rep * 2)
    assert np.array_equal(env.step(env.action_space.sample())[0][LAYOUT.dim :], rep * 2)
    with pytest.raises(ConfigError, match=r"\(5,\)"):
        env.set_representation(np.zeros(4))
    with pytest.raises(ConfigError, match="non-finite"):
        env.set_representation(np.full(5, np.nan))
    env.close()


def test_new_goal_every_reset_is_seeded():
    def goals(seed):
        env = NewGoalEveryReset(CausalWorldEnv(seed=seed))
        out = [env.reset(seed=seed)[0][GOAL]] + [env.reset()[0][GOAL] for _ in range(2)]
        env.close()
        return np.array(out)

    a, b = goals(1), goals(1)
    assert np.array_equal(a, b)
    assert len({tuple(g) for g in a}) == 3
    assert not np.array_equal(a, goals(2))


def test_episode_representation_probes_then_restarts_from_the_same_start():
    horizon = 4
    windows = []

    def encoder(window):
        windows.append(window)
        return window[-1, :3].copy()

    base = NewGoalEveryReset(CausalWorldEnv(seed=3))
    env = EpisodeRepresentation(base, encoder, horizon, PretrainedActor("pushing"), np.zeros(3))
    obs, _ = env.reset(seed=3)
    (window,) = windows
    assert window.shape == (horizon, LAYOUT.dim)
    assert np.array_equal(obs[: LAYOUT.dim], window[0])  # restarted from the probed start
    assert np.array_equal(obs[LAYOUT.dim :], window[-1, :3])
    assert not np.array_equal(window[0], window[-1])  # the probe moved the robot
    assert env.unwrapped.step_index == 0 and env.probe_steps == horizon - 1
    env.close()


def test_latched_confounders_are_seeded_and_read_back_from_the_simulator():
    env = LatchedConfounders(NewGoalEveryReset(CausalWorldEnv(seed=0, ranges=WIDE)), WIDE)
    draws = []
    for seed in (4, 4, 5):
        _, info = env.reset(seed=seed)
        state = env.unwrapped.state_variables()
        for r in WIDE:
            assert info["confounders"][r.target.value] == current_value(r.target, state)
            assert r.contains(info["confounders"][r.target.value][0])
        draws.append(info["confounders"])
    assert draws[0] == draws[1] != draws[2]
    env.close()


def test_a_held_out_corner_is_never_drawn():
    corner = parse_ranges("block_mass=0.1:0.4,floor_friction=0.5:1.2")

    def excluded(values):
        return all(r.contains(values[r.target.value][0]) for r in corner)

    env = LatchedConfounders(CausalWorldEnv(seed=1, ranges=WIDE), WIDE, excluded)
    for seed in range(20):
        assert not excluded(env.reset(seed=seed)[1]["confounders"])
    env.close()
