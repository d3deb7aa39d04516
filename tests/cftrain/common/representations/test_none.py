"""``none``: the observation alone, in training and at evaluation."""

import numpy as np

from cfdata.data.layout import LAYOUT
from cftrain.common.agent import AgentPolicy
from cftrain.common.config import Variant
from cftrain.common.envs import make_env
from cftrain.common.representations import get
from tests.helpers import tiny


def test_none_appends_nothing_and_is_the_default_without_a_cf_model():
    cfg = tiny(Variant.INTERVENE).validate()
    assert cfg.rep_mode == "none" and cfg.arm is get("none")
    env, wrapper = make_env(cfg)
    assert wrapper is None and env.observation_space.shape == (LAYOUT.dim,)
    assert env.reset(seed=0)[0].shape == (LAYOUT.dim,)
    env.close()
    parts = get("none").agent_parts(cfg, None, 0, None, np.ones(3, np.float32))
    assert parts.constant is None and parts.episode_rep is None and parts.width == 0
    agent = AgentPolicy(model=None)
    assert get("none").pipeline(agent, None, cfg, "pushing", 0) is None  # CausalWorld's own
