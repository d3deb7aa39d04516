"""``constant``: the CF model's one vector on every observation in training, and at evaluation
the vector the checkpoint saved."""

import numpy as np

from cfdata.data.layout import LAYOUT
from cfmodels.rep import CausalRepresentation
from cftrain.common.config import Variant
from cftrain.common.envs import make_env
from cftrain.common.representations import get
from tests.helpers import tiny


def test_constant_appends_the_cf_models_vector_and_is_the_default_with_one(cf_model):
    rep = CausalRepresentation.load(cf_model)
    cfg = tiny(Variant.CF_INTERVENE, cf_model).validate()
    assert cfg.rep_mode == "constant" and cfg.arm is get("constant")
    env, wrapper = make_env(cfg, rep)
    obs, _ = env.reset(seed=0)
    np.testing.assert_array_equal(obs[LAYOUT.dim :], rep.constant)
    step_obs = env.step(np.zeros(9, np.float32))[0]
    np.testing.assert_array_equal(step_obs[LAYOUT.dim :], rep.constant)
    wrapper.set_representation(rep.constant * 2)  # as causalcf-iter hands a refit over
    np.testing.assert_array_equal(env.step(np.zeros(9))[0][LAYOUT.dim :], rep.constant * 2)
    env.close()


def test_at_evaluation_the_agent_has_the_vector_it_is_given(cf_model):
    rep = CausalRepresentation.load(cf_model)
    cfg = tiny(Variant.CF_INTERVENE, cf_model)
    saved = np.linspace(-1, 1, rep.dim).astype(np.float32)
    parts = get("constant").agent_parts(cfg, rep, 0, None, saved)
    assert parts.episode_rep is None and parts.width == rep.dim
    np.testing.assert_array_equal(parts.constant, saved)
    assert get("constant").recording_encoder(cfg, rep) is None
