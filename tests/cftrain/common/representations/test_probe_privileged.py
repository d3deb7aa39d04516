"""``probe-privileged`` (privileged): U from a probe of each episode's start, the episode then
started again from the same state, in training and in causalcf-iter's recordings."""

import numpy as np

from cfdata.data.layout import LAYOUT
from cfmodels.rep import CausalRepresentation
from cftrain.common.agent import EpisodeEncoder
from cftrain.common.config import TrainConfig, Variant
from cftrain.common.envs import make_env
from cftrain.common.representations import canonical, get
from cftrain.common.wrappers import EpisodeRepresentation
from tests.helpers import tiny


def test_training_probes_each_start_and_restarts_it(cf_model):
    rep = CausalRepresentation.load(cf_model)
    cfg = tiny(Variant.CF_INTERVENE, cf_model, rep_mode="probe-privileged").validate()
    assert cfg.arm.privileged and cfg.arm.needs_cf_model
    env, wrapper = make_env(cfg, rep)
    assert isinstance(wrapper, EpisodeRepresentation)
    obs, _ = env.reset(seed=3)
    assert wrapper.probe_steps == rep.horizon - 1
    first = wrapper.unwrapped.reset()[0]  # the latched start the episode restarted from
    np.testing.assert_array_equal(obs[: LAYOUT.dim], first)
    u = obs[LAYOUT.dim :]
    assert u.shape == rep.constant.shape and not np.array_equal(u, rep.constant)
    env.close()


def test_its_recordings_probe_with_the_pretrained_actor_and_its_old_name_is_read(cf_model):
    rep = CausalRepresentation.load(cf_model)
    cfg = tiny(Variant.CF_INTERVENE, cf_model, rep_mode="probe-privileged")
    encoder = get("probe-privileged").recording_encoder(cfg, rep)
    assert isinstance(encoder, EpisodeEncoder) and encoder.horizon == rep.horizon
    assert canonical("episode") == "probe-privileged"
    old = {**cfg.to_json(), "rep_mode": "episode"}
    assert TrainConfig.from_json(old).arm is get("probe-privileged")
