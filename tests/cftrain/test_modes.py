"""Training and evaluation in every representation mode, and the residual warm start."""

import json

import numpy as np
import pytest

from cfdata.base.errors import ConfigError
from cfdata.data.layout import LAYOUT
from cfdata.sim.actors import PretrainedActor
from cfdata.sim.ranges import parse_ranges
from cftrain.common.config import EvalConfig, TrainConfig, Variant
from cftrain.common.envs import make_env
from cftrain.common.wrappers import ResidualAction
from cftrain.evaluation.output import run_eval as evaluate
from cftrain.training.sac import new_sac, train
from tests.helpers import tiny

WIDE = parse_ranges("block_mass=0.015:0.4,floor_friction=0.3:1.2")


@pytest.mark.parametrize("form", ["substep", "target", "torque"])
def test_the_residual_agent_starts_at_the_pretrained_actors_actions(form):
    """At r = 0 the sub-step form sends the actor's action and asks the controller's clipped
    torque at every sub-step (the actor's episode bit for bit); the target form sends the actor's
    action; the earlier torque form the action whose torque on the step's first sub-step is the
    actor's."""
    cfg = tiny(Variant.INTERVENE, residual=True, confounder_range=WIDE, residual_form=form)
    cfg = cfg.validate()
    assert cfg.residual_alpha == {"substep": 1.0, "target": 0.3, "torque": 3.0}[form]
    env, _ = make_env(cfg)
    model = new_sac(cfg, env, "cpu")
    residual = env
    while not isinstance(residual, ResidualAction):
        residual = residual.env
    actor = PretrainedActor("pushing")
    control = env.unwrapped.controller()
    obs, _ = env.reset(seed=0)
    for _ in range(5):
        r = model.predict(obs, deterministic=True)[0]
        assert np.all(r == 0.0)
        raw = obs[: LAYOUT.dim]
        sent, own = residual.combine(obs, r), actor.act(raw)
        if form != "torque":
            np.testing.assert_array_equal(sent, own)
        else:
            q, qdot = control.state(raw)
            np.testing.assert_allclose(
                control.torque(sent, q, qdot), control.torque(own, q, qdot), atol=1e-5
            )
        obs, *_ = env.step(r)
        assert (env.unwrapped.torque_hook is None) and (
            form != "substep" or env.unwrapped.last_torques is not None
        )
    env.close()


def test_a_run_written_before_the_residual_form_was_stored_is_read_as_the_target_form():
    cfg = tiny(Variant.INTERVENE, residual=True, residual_form="target").validate()
    old = cfg.to_json()
    del old["residual_form"]
    assert TrainConfig.from_json(old) == cfg
    assert TrainConfig.from_json(tiny(Variant.INTERVENE).to_json()).residual_form == "substep"


@pytest.mark.slow
@pytest.mark.parametrize(
    "variant,mode,width",
    [
        (Variant.CF_INTERVENE, "online", 65),
        (Variant.CF_INTERVENE, "shuffled", 65),
        (Variant.INTERVENE, "oracle", 2),
        (Variant.INTERVENE, "none", 0),
    ],
)
def test_every_mode_trains_and_evaluates_as_it_trained(variant, mode, width, cf_model, tmp_path):
    cf = cf_model if variant is Variant.CF_INTERVENE else None
    cfg = tiny(variant, cf, rep_mode=mode, confounder_range=WIDE, residual=True, episode_steps=40)
    run = tmp_path / "run"
    train(cfg, run)
    saved = json.loads((run / "config.json").read_text())
    assert saved["rep_mode"] == mode and saved["confounder_range"] == [str(r) for r in WIDE]
    assert TrainConfig.from_json(saved) == cfg
    assert (run / "shuffle_pool.npy").is_file() == (mode == "shuffled")
    result = evaluate(EvalConfig(run=run, protocols=("P0",), episodes=1))
    scores = json.loads((result.out / "scores.json").read_text())
    assert 0.0 <= scores["protocols"]["P0"]["full_integrated"]["mean"] <= 1.0
    assert 0.0 <= scores["protocols"]["P0"]["changed_fraction"] <= 1.0
    assert scores["label"].split(" (")[0].endswith("substep-residual")
    assert ("(privileged)" in scores["label"]) == cfg.arm.privileged
    from cftrain.common.sb3 import SAC

    model = SAC.load(run / "checkpoints/step-000000150/sac.zip")
    assert model.observation_space.shape == (LAYOUT.dim + width,)


@pytest.mark.parametrize(
    "kw,message",
    [
        (dict(variant=Variant.INTERVENE, rep_mode="oracle"), "needs confounders that vary"),
        (dict(variant=Variant.INTERVENE, rep_mode="online"), "needs a CF model"),
        (dict(variant=Variant.CF_INTERVENE, rep_mode="oracle", cf_model="m"), "takes no"),
        (dict(heldout_corner=WIDE[:1]), "without --confounder-range"),
        (dict(residual_alpha=0.0), "--residual-alpha"),
        (dict(residual_alpha=3.0, residual_form="target"), "--residual-alpha <= 2"),
        (dict(residual_alpha=5.0, residual_form="torque"), "--residual-alpha <= 4"),
        (dict(residual_alpha=2.5), "--residual-alpha <= 2"),
        (dict(episode_steps=0), "--episode-steps"),
    ],
)
def test_bad_mode_settings_are_refused(kw, message):
    with pytest.raises(ConfigError, match=message):
        TrainConfig(**kw).validate()
