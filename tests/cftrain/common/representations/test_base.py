"""What every arm shares (:mod:`cftrain.common.representations.base`): an arm's training wrapper
and its agent at evaluation run the same per-episode objects, so the agent sees at evaluation
exactly what it saw in training."""

import numpy as np
import pytest

from cfmodels.rep import CausalRepresentation
from cftrain.common.agent import AgentPolicy
from cftrain.common.config import TrainConfig, Variant
from cftrain.common.representations import get
from cftrain.common.representations.base import AgentParts
from tests.cftrain.common.representations.world import WIDE, D, world


@pytest.mark.parametrize("name", ["online", "shuffled", "oracle"])
def test_training_and_evaluation_see_the_same_appended_vectors(name, cf_model):
    rep = CausalRepresentation.load(cf_model)
    arm = get(name)
    variant = Variant.CF_INTERVENE if arm.needs_cf_model else Variant.INTERVENE
    model_dir = cf_model if arm.needs_cf_model else None
    cfg = TrainConfig(variant=variant, cf_model=model_dir, rep_mode=name, confounder_range=WIDE)
    pool = np.random.default_rng(0).normal(size=(4, rep.dim)).astype(np.float32)
    seen_by_model = []

    class Model:
        def predict(self, x, deterministic):
            seen_by_model.append(x)
            return np.zeros(9, np.float32), None

    env = arm.wrap(world(), cfg, rep, pool)
    parts = arm.agent_parts(cfg, rep, cfg.seed, pool, None)
    agent = AgentPolicy(Model(), parts.constant, episode_rep=parts.episode_rep)
    assert parts.width == env.observation_space.shape[0] - D > 0
    wrapped = []
    for episode in range(2):
        obs, info = env.reset(seed=6 + episode)
        agent.begin(obs[:D], info)
        wrapped.append(obs)
        for _ in range(rep.horizon + 1):
            agent.act(wrapped[-1][:D])
            wrapped.append(env.step(np.zeros(9, np.float32))[0])
        wrapped.pop()  # the agent does not act on the last observation of an episode
    assert len(seen_by_model) == len(wrapped)
    for x, o in zip(seen_by_model, wrapped, strict=True):
        np.testing.assert_array_equal(x, o)
    env.close()


def test_the_width_is_that_of_what_is_appended():
    assert AgentParts().width == 0
    assert AgentParts(constant=np.zeros(7, np.float32)).width == 7
