"""A residual SAC that starts as the pretrained actor and stays near it while the critic warms
up: before any update its deterministic policy scores exactly as the actor on the same episodes;
its noise starts small; during the warm-up the actor does not move and the critic does; its
periodic scores are written, and a resume drops the rows taken after its checkpoint."""

import csv

import numpy as np
import pytest
import torch

from cfdata.sim.actors import PretrainedActor
from cfdata.sim.ranges import parse_ranges
from cftrain.common.config import Variant
from cftrain.common.envs import make_env
from cftrain.common.episodes import EpisodeWorld, episode_seeds, run_episode
from cftrain.training.sac import new_sac, train
from cftrain.training.scoring import SCORE_PROTOCOL, score_policy
from tests.helpers import tiny

RANGES = parse_ranges("block_mass=0.015:0.4,floor_friction=0.3:1.2")


def _cfg(**kw):
    base = dict(residual=True, confounder_range=RANGES, episode_steps=60, score_episodes=2)
    return tiny(Variant.INTERVENE, **{**base, **kw}).validate()


class _Ranges:
    ranges, excluded = RANGES, None


def test_before_any_update_the_residual_policy_scores_exactly_as_the_actor():
    cfg = _cfg()
    env, _ = make_env(cfg)
    try:
        model = new_sac(cfg, env, "cpu")
        row = score_policy(cfg, model, None, None, None)
    finally:
        env.close()
    world, actor = EpisodeWorld(_Ranges(), "pushing"), PretrainedActor("pushing")
    try:
        seeds = episode_seeds(cfg.seed, SCORE_PROTOCOL, cfg.score_episodes)
        own = [run_episode(world, actor, s, steps=60)["full_integrated"] for s in seeds]
    finally:
        world.close()
    assert row["score"] == np.mean(own)
    assert row["changed_fraction"] == 0.0 and row["torque_change"] == 0.0


def test_the_residuals_noise_starts_small_and_its_mean_at_zero():
    cfg = _cfg()
    env, _ = make_env(cfg)
    try:
        model = new_sac(cfg, env, "cpu")
        obs = torch.as_tensor(np.random.default_rng(0).normal(size=(64, 56)), dtype=torch.float32)
        mean, log_std, _ = model.actor.get_action_dist_params(obs)
        assert torch.all(mean == 0) and torch.allclose(log_std, torch.tensor(-3.0))
        r = np.stack([model.predict(o.numpy(), deterministic=False)[0] for o in obs])
        assert np.abs(r).max() < 0.3 and 0.02 < r.std() < 0.08
        assert model.learning_starts == 0  # no uniform-random first steps
        old = new_sac(_cfg(residual_log_std=None, residual_warmup=None), env, "cpu")
        assert old.learning_starts == cfg.sac.learning_starts
        _, old_log_std, _ = old.actor.get_action_dist_params(obs)
        assert old_log_std.abs().max() < 1.5  # SB3's own head, about e^0
    finally:
        env.close()


def _agent_at(run, step: int):
    from cfdata.sim.sb3file import load_agent

    return load_agent(run / f"checkpoints/step-{step:09d}/sac.zip", device="cpu")


def test_during_the_warm_up_only_the_critic_learns_and_a_resume_inside_it_keeps_that(tmp_path):
    """A warm-up longer than the run: the actor's weights at the end (trained 100 steps, then
    resumed to 150, inside the warm-up) are its first ones exactly; the critic's are not."""
    cfg = _cfg(residual_warmup=1000)
    env, _ = make_env(cfg)
    start = new_sac(cfg, env, "cpu")
    actor0 = {k: v.clone() for k, v in start.actor.state_dict().items()}
    critic0 = {k: v.clone() for k, v in start.critic.state_dict().items()}
    env.close()
    run = tmp_path / "run"
    train(_cfg(residual_warmup=1000, steps=100), run)
    train(cfg, run, resume=True)
    model = _agent_at(run, 150)
    actor, critic = model.actor.state_dict(), model.critic.state_dict()
    assert all(torch.equal(actor[k], actor0[k]) for k in actor)
    assert any(not torch.equal(critic[k], critic0[k]) for k in critic)


def test_after_the_warm_up_the_actor_learns_with_a_fresh_adam(tmp_path):
    """Released at step 50 of 150: the actor has moved, and its Adam counts only the updates
    since the release (not the warm-up's empty ones)."""
    cfg = _cfg(residual_warmup=50)
    train(cfg, tmp_path / "run")
    model = _agent_at(tmp_path / "run", 150)
    steps = {int(s["step"]) for s in model.actor.optimizer.state.values()}
    assert steps and max(steps) <= 101, steps
    zero = new_sac(cfg, make_env(cfg)[0], "cpu").actor.state_dict()
    assert any(not torch.equal(v, zero[k]) for k, v in model.actor.state_dict().items())


def test_periodic_scores_are_written_and_a_resume_drops_the_later_rows(tmp_path):
    run = tmp_path / "run"
    cfg = _cfg(score_every=50, steps=100)
    train(cfg, run)
    with open(run / "scores.csv") as f:
        rows = list(csv.DictReader(f))
    assert [int(r["step"]) for r in rows] == [0, 50, 100]
    assert float(rows[0]["changed_fraction"]) == 0.0
    assert 0.03 < float(rows[1]["noise_std"]) < 0.07  # e^-3, the critic warming up
    with open(run / "scores.csv", "a") as f:
        f.write("120,0.5,0,0,0.05\n")  # a row a killed run wrote after its checkpoint
    train(_cfg(score_every=50, steps=150), run, resume=True)
    with open(run / "scores.csv") as f:
        steps = [int(r["step"]) for r in csv.DictReader(f)]
    assert steps == [0, 50, 100, 150]


def test_a_run_started_afresh_keeps_no_earlier_scores(tmp_path):
    from cftrain.common.runfolder import RunFolder

    run = RunFolder(tmp_path)
    run.scores.write_text("step,score,changed_fraction,torque_change,noise_std\n0,0.5,0,0,0\n")
    run.truncate_scores(-1)
    assert run.scores.read_text() == "step,score,changed_fraction,torque_change,noise_std\n"


def test_a_run_made_before_the_residuals_start_was_stored_resumes_as_it_was():
    """An older config (no noise, warm-up, anchor or target entropy stored) reads as SB3's own
    start and compares equal to its reading, so that it resumes; causalcf-iter refuses the
    sub-step residual (its recordings hold actions, which that form acts below)."""
    from cfdata.base.errors import ConfigError
    from cftrain.common.config import TrainConfig
    from cftrain.common.runfolder import fixed_fields

    old = _cfg(residual_form="torque").to_json()
    for key in ("residual_log_std", "residual_warmup", "residual_anchor"):
        del old[key]
    del old["sac"]["target_entropy"]
    read = TrainConfig.from_json(old)
    assert read.residual_log_std is None and read.residual_warmup is None
    assert read.residual_anchor == 0.0 and read.sac.target_entropy is None
    assert fixed_fields(old) == fixed_fields(read.to_json())
    with pytest.raises(ConfigError, match="causalcf-iter"):
        tiny(Variant.CAUSALCF_ITER, "m", residual=True).validate()


def test_a_target_entropy_learns_the_coefficient_from_its_start():
    from dataclasses import replace

    from cfdata.base.errors import ConfigError

    cfg = _cfg()
    sac = replace(cfg.sac, ent_coef=1e-5, target_entropy=-14.0)
    env, _ = make_env(cfg)
    try:
        model = new_sac(replace(cfg, sac=sac), env, "cpu")
        assert model.target_entropy == -14.0 and model.ent_coef_optimizer is not None
        assert float(model.log_ent_coef.detach().exp()) == pytest.approx(1e-5)
        assert new_sac(cfg, env, "cpu").ent_coef_optimizer is None  # fixed, as the reference
    finally:
        env.close()
    with pytest.raises(ConfigError, match="target-entropy"):
        replace(cfg, sac=replace(sac, ent_coef=0.0)).validate()


def test_the_anchor_adds_the_gradient_of_its_term_to_the_actors_loss():
    """With the anchor's hook the gradient of any actor loss is that of the loss plus
    ``weight * mean ||mu||^2``, computed by hand; acting and no-grad forwards are untouched."""
    from cftrain.training.callbacks import AnchorToActor

    cfg = _cfg()
    env, _ = make_env(cfg)
    try:
        model = new_sac(cfg, env, "cpu")
        with torch.no_grad():  # a mean away from zero, so that the term has a gradient
            model.actor.mu.bias.fill_(0.3)
        obs = torch.as_tensor(np.random.default_rng(1).normal(size=(8, 56)), dtype=torch.float32)

        def grads(extra: float) -> torch.Tensor:
            model.actor.zero_grad()
            torch.manual_seed(0)  # the same sampled actions every time
            actions, _ = model.actor.action_log_prob(obs)
            loss = actions.sum()
            if extra:  # the term by hand, on a forward of its own
                features = model.actor.extract_features(obs, model.actor.features_extractor)
                mu = model.actor.mu(model.actor.latent_pi(features))
                loss = loss + extra * (mu**2).sum(dim=1).mean()
            loss.backward()
            return model.actor.mu.weight.grad.clone()

        plain = grads(0.0)
        anchor = AnchorToActor(0.5)
        anchor.init_callback(model)
        anchor.on_training_start(locals(), globals())
        hooked = grads(0.0)
        anchor.on_training_end()  # the hook removed: the term by hand instead
        by_hand = grads(0.5)
        assert not torch.allclose(plain, hooked)
        torch.testing.assert_close(hooked, by_hand)
    finally:
        env.close()
