"""The representation modes append what they claim and nothing else reaches them."""

import numpy as np
import pytest

from cfdata.data.interventions import Intervention, Scope, Space, Target, current_value
from cfdata.data.layout import LAYOUT
from cfdata.sim.actors import PretrainedActor
from cfdata.sim.env import CausalWorldEnv
from cfdata.sim.ranges import parse_ranges
from cfmodels.rep import CausalRepresentation
from cftrain.common.episode_reps import OnlineRep, OracleRep, ShuffledRep
from cftrain.common.wrappers import AppendRepresentation, LatchedConfounders, NewGoalEveryReset

WIDE = parse_ranges("block_mass=0.015:0.4,floor_friction=0.3:1.2")
D = LAYOUT.dim


def _env(rep=None, seed=0):
    env = LatchedConfounders(NewGoalEveryReset(CausalWorldEnv(seed=seed, ranges=WIDE)), WIDE)
    return AppendRepresentation(env, rep) if rep is not None else env


def test_latched_confounders_are_seeded_and_read_back_from_the_simulator():
    env = _env()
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


def test_online_u_is_the_encoders_u_of_the_agents_own_first_t_observations(cf_model):
    rep = CausalRepresentation.load(cf_model)
    T = rep.horizon
    env = _env(OnlineRep(rep.infer, T, rep.dim))
    actor = PretrainedActor("pushing")
    obs, _ = env.reset(seed=2)
    seen = [obs]
    for _ in range(T + 3):
        obs, *_ = env.step(actor.act(obs[:D]))
        seen.append(obs)
    for t in range(T - 1):
        assert not seen[t][D:].any()  # zeros and the indicator 0 before the T-th observation
    u = rep.infer(np.stack([o[:D] for o in seen[:T]]))
    for t in range(T - 1, T + 3):
        np.testing.assert_array_equal(seen[t][D:-1], u)
        assert seen[t][-1] == 1.0
    # a change the agent has not observed (the block's mass, after its window) leaves U alone
    env.unwrapped.intervene(
        Intervention(Target.BLOCK_MASS, 0.39, scope=Scope.STEP, step=T + 3, space=Space.RANGE)
    )
    later, *_ = env.step(actor.act(seen[-1][:D]))
    np.testing.assert_array_equal(later[D:-1], u)
    env.close()


def test_shuffled_shows_a_u_of_its_fixed_pool_on_the_online_schedule():
    T = 5
    pool = np.arange(12, dtype=np.float32).reshape(3, 4)
    shuffled = ShuffledRep(pool, T, seed=0)
    env = _env(shuffled)
    actor = PretrainedActor("pushing")
    shown = []
    for episode in range(6):
        obs, _ = env.reset(seed=10 + episode)
        assert not obs[D:].any()  # nothing before the T-th observation
        for _ in range(T - 2):
            obs, *_ = env.step(actor.act(obs[:D]))
            assert not obs[D:].any()
        obs, *_ = env.step(actor.act(obs[:D]))  # the T-th observation
        assert obs[-1] == 1.0 and any(np.array_equal(obs[D:-1], u) for u in pool)
        later, *_ = env.step(actor.act(obs[:D]))
        np.testing.assert_array_equal(later[D:], obs[D:])
        shown.append(tuple(obs[D:-1]))
    assert len(set(shown)) > 1  # drawn per episode
    again = ShuffledRep(pool, T, seed=0)
    drawn = []
    for _ in range(6):
        again.reset(None, {})
        drawn.append(tuple(again.drawn[:-1]))
    assert drawn == shown  # seeded: the same draws whatever the episodes held
    env.close()


def test_the_oracle_clips_values_beyond_its_training_ranges_and_counts_them():
    oracle = OracleRep(WIDE)
    inside = oracle.reset(None, {"confounders": {"block_mass": (0.2,), "floor_friction": (0.5,)}})
    assert np.all(np.abs(inside) < 1) and oracle.clipped == 0
    beyond = oracle.reset(None, {"confounders": {"block_mass": (0.6,), "floor_friction": (0.5,)}})
    assert beyond[0] == 1.0 and oracle.clipped == 1


def test_the_oracle_appends_the_true_values_normalised():
    env = _env(OracleRep(WIDE))
    obs, info = env.reset(seed=3)
    expected = [r.normalise(info["confounders"][r.target.value][0]) for r in WIDE]
    np.testing.assert_allclose(obs[D:], expected, rtol=1e-6)
    assert np.all(np.abs(obs[D:]) <= 1.0)
    step_obs, *_ = env.step(np.zeros(9, np.float32))
    np.testing.assert_array_equal(step_obs[D:], obs[D:])
    env.close()


@pytest.mark.parametrize("mode", ["online", "oracle"])
def test_training_and_evaluation_see_the_same_appended_vectors(mode, cf_model):
    """The wrapper (training) and AgentPolicy (evaluation) run the same objects."""
    from cftrain.common.agent import AgentPolicy

    rep = CausalRepresentation.load(cf_model)
    make = {
        "online": lambda: OnlineRep(rep.infer, rep.horizon, rep.dim),
        "oracle": lambda: OracleRep(WIDE),
    }[mode]
    seen_by_model = []

    class Model:
        def predict(self, x, deterministic):
            seen_by_model.append(x)
            return np.zeros(9, np.float32), None

    env = _env(make())
    agent = AgentPolicy(Model(), episode_rep=make())
    obs, info = env.reset(seed=6)
    agent.begin(obs[:D], info)
    wrapped = [obs]
    for _ in range(rep.horizon + 1):
        agent.act(wrapped[-1][:D])
        wrapped.append(env.step(np.zeros(9, np.float32))[0])
    for x, o in zip(seen_by_model, wrapped, strict=False):
        np.testing.assert_array_equal(x, o)
    env.close()
