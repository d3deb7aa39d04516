"""``online``: the encoder's U of the agent's own first T observations, nothing before them and
nothing it has not observed."""

import numpy as np

from cfdata.data.interventions import Intervention, Scope, Space, Target
from cfdata.sim.actors import PretrainedActor
from cfmodels.rep import CausalRepresentation
from cftrain.common.representations.online import OnlineRep
from tests.cftrain.common.representations.world import D, world


def test_online_u_is_the_encoders_u_of_the_agents_own_first_t_observations(cf_model):
    rep = CausalRepresentation.load(cf_model)
    T = rep.horizon
    env = world(OnlineRep(rep.infer, T, rep.dim))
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
