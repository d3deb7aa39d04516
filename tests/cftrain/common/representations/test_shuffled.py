"""``shuffled``: a U of the run's fixed pool, drawn per episode (seeded) and shown on the online
schedule; no pool, no arm."""

import numpy as np
import pytest

from cfdata.sim.actors import PretrainedActor
from cftrain.common.representations import get
from cftrain.common.representations.shuffled import ShuffledRep
from tests.cftrain.common.representations.world import D, world


def test_shuffled_shows_a_u_of_its_fixed_pool_on_the_online_schedule():
    T = 5
    pool = np.arange(12, dtype=np.float32).reshape(3, 4)
    shuffled = ShuffledRep(pool, T, seed=0)
    env = world(shuffled)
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


def test_the_shuffled_arm_needs_its_runs_pool():
    with pytest.raises(ValueError, match="shuffle pool"):
        get("shuffled").episode_rep(None, None, 0, None)
