"""The manipulation check on the real CausalWorld: CausalWorld's own controller, a saturating
action that the gain knob cannot change, and the effort cap that acts below the clip."""

import numpy as np
import pytest

from cfdata.data.layout import LAYOUT
from cfdata.sim.env import CausalWorldEnv
from cftrain.common.knobs import KnobActor
from cftrain.common.manipulation import INERT, Controller, TorqueWatch, changed_fractions, check

_Q = LAYOUT.slice("robot.joint_positions")


@pytest.fixture(scope="module")
def env():
    e = CausalWorldEnv("pushing", seed=0)
    yield e
    e.close()


class _FarTargets:
    """Every joint's target at the end of its range farther from where the joint starts:
    a saturating action (target +-1, joint errors of 1.6-3.8 rad)."""

    name = "far"

    def __init__(self, first_obs):
        self.action = np.where(first_obs[_Q] > 0, -1.0, 1.0).astype(np.float32)

    def act(self, obs):
        return self.action


def _states(env, policy_of, steps=20):
    obs, _ = env.reset()
    policy = policy_of(obs)
    out = [obs]
    for _ in range(steps - 1):
        out.append(env.step(policy.act(out[-1]))[0])
    return policy, np.array(out)


def test_the_torque_is_causal_world_s_own_on_live_states(env):
    robot = env._cw._robot
    c = Controller.of(robot)
    assert np.array_equal(c.kp, robot._position_gains) and c.cap == robot._max_motor_torque
    rng = np.random.default_rng(0)
    obs, _ = env.reset()
    for _ in range(15):
        a = rng.uniform(-1, 1, 9).astype(np.float32)
        target = robot._robot_actions.denormalize_action(a)
        own = robot._safety_torque_check(robot.compute_pd_control_torques(target))
        q, qdot = c.state(obs)
        assert np.allclose(q, robot.get_latest_full_state()["positions"], atol=1e-5)
        assert np.allclose(c.torque(a, q, qdot), own, atol=1e-4)
        obs = env.step(a)[0]


def test_a_saturating_action_leaves_gain_inert_and_the_effort_cap_acts(env):
    far, states = _states(env, _FarTargets)
    c = Controller.of(env._cw._robot)
    q, qdot = c.state(states)
    assert (np.abs(c.target(far.action) - q) > 10 * c.delta_sat).all()  # far beyond the clip
    fraction = {
        name: changed_fractions(KnobActor(far, kind, v, control=c), far, [states], c)[0]
        for name, kind, v in [("g0.5", "gain", 0.5), ("g3", "gain", 3.0), ("s0.8", "scale", 0.8)]
        + [("e0.5", "effort", 0.5)]
    }
    assert fraction["g0.5"] < 0.05 and fraction["g3"] < 0.05 and fraction["s0.8"] < 0.05
    assert check([fraction["g0.5"]])["inert"]
    assert fraction["e0.5"] > 0.9 and not check([fraction["e0.5"]])["inert"]


def test_the_effort_cap_scales_the_torque_at_rest_and_is_the_actor_at_1(env):
    obs, _ = env.reset()
    far = _FarTargets(obs)
    c = Controller.of(env._cw._robot)
    q, qdot = c.state(obs)
    assert np.allclose(qdot, 0, atol=1e-6)
    for e in (0.25, 0.5, 0.75):
        capped = KnobActor(far, "effort", e, control=c).act(obs)
        assert np.allclose(np.abs(c.torque(capped, q, qdot)), e * c.cap, rtol=1e-4)
    assert np.array_equal(KnobActor(far, "effort", 1.0, control=c).act(obs), far.action)
    with pytest.raises(ValueError, match="effort cap"):
        KnobActor(far, "effort", 1.5, control=c)


def test_on_real_pushing_episodes_the_effort_knobs_pass_and_gain_does_not():
    """The pretrained actor, 2 episodes of 40 steps, each knob's own states."""
    from cfdata.sim.actors import PretrainedActor
    from cftrain.analysis.voi import Grid
    from cftrain.evaluation.confounder_eval import EpisodeWorld, run_episode

    (protocol,) = Grid((0.1, 0.25), (0.6, 0.9)).protocols()
    world, base = EpisodeWorld(protocol, "pushing"), PretrainedActor("pushing")
    out = {}
    try:
        for kind, v in [("gain", 2.0), ("effort", 0.5), ("effort_strike", 0.75)]:
            watch = TorqueWatch(KnobActor(base, kind, v), base)
            for seed in (5, 6):
                run_episode(world, watch, seed, steps=40)
            out[kind] = watch.fractions()
    finally:
        world.close()
    assert all(len(f) == 2 for f in out.values())  # one figure per episode
    assert check(out["gain"])["changed_fraction"] < INERT
    assert check(out["effort"])["changed_fraction"] >= INERT
    assert check(out["effort_strike"])["changed_fraction"] >= INERT  # on its 30 steps


def test_the_check_is_the_median_over_episodes():
    r = check([0.1, 0.2, 0.9])
    assert r["changed_fraction"] == pytest.approx(0.2) and r["inert"]
    assert not check([0.3, 0.3, 0.0])["inert"]


def test_the_residual_agent_is_checked_against_its_base_actor(env):
    """A random residual of 0.3 over the saturating actor: the clip leaves it inert."""
    from cftrain.common.agent import AgentPolicy, RandomResidual, Residual
    from cftrain.common.manipulation import reference_of

    far, states = _states(env, _FarTargets)
    agent = AgentPolicy(None, residual=Residual(far, 0.3))
    assert reference_of(agent) is far and reference_of(KnobActor(far, "gain", 2.0)) is far
    random = RandomResidual(far, 0.3, seed=0)
    assert reference_of(random) is far
    (fraction,) = changed_fractions(random, far, [states], Controller.of(env._cw._robot))
    assert fraction < INERT


def test_capped_asks_the_base_torque_held_to_its_margin_plus_the_extra(env):
    """On live states the controller's torque of ``capped(a, obs, e, x)`` is the base's
    proportional torque clipped to ``e`` caps, plus ``x`` caps, then the controller's clips."""
    c = Controller.of(env._cw._robot)
    far, states = _states(env, _FarTargets)
    rng = np.random.default_rng(0)
    for obs in states[1:]:
        a, x = far.act(obs), rng.uniform(-1, 1, 9)
        sent = c.capped(a, obs, 2.0, x)
        q, qdot = c.state(obs)
        base = c.kp * (c.target(a) - q) - c.kv * qdot
        want = np.clip(np.clip(base, -2 * c.cap, 2 * c.cap) + x * c.cap, -c.cap, c.cap)
        want = np.clip(want - c.kd * qdot, -c.cap, c.cap)
        inside = np.abs(sent) < 1  # not clipped to the joint range
        np.testing.assert_allclose(c.torque(sent, q, qdot)[inside], want[inside], atol=1e-5)


def test_the_torque_residual_has_the_authority_the_target_residual_lacks(env):
    """Random residuals over the saturating actor: the target form (alpha 0.3) is inert; the
    torque form (alpha 3) changes the torque where r < -1/3 (the base's 2 caps plus 3 r caps fall
    below 1 cap), a third of joint-steps; at r = 0 it changes none."""
    from cftrain.common.agent import RandomResidual, Residual

    c = Controller.of(env._cw._robot)
    far, states = _states(env, _FarTargets)
    fractions = {
        form: changed_fractions(RandomResidual(far, alpha, 0, form), far, [states], c)[0]
        for form, alpha in (("target", 0.3), ("torque", 3.0))
    }
    assert fractions["target"] < INERT < fractions["torque"]
    assert fractions["torque"] == pytest.approx(1 / 3, abs=0.08)
    zero = Residual(far, 3.0, "torque", c)
    assert not any(c.changed(o, zero.combine(o, np.zeros(9)), far.act(o)).any() for o in states)
    with pytest.raises(ValueError, match="residual form"):
        Residual(far, 0.3, "joints")


def test_a_watched_knob_starts_again_with_every_rolled_out_episode(env):
    """Through ``rollout`` (which tells an episodic policy where each episode starts) a watched
    strike knob counts its steps from each episode's start and each episode gets its record."""
    from cfdata.sim.rollout import rollout

    far = _FarTargets(env.reset(seed=0)[0])
    watch = TorqueWatch(KnobActor(far, "strike", 2.0), far, Controller.of(env._cw._robot))
    for seed in (1, 2):
        obs, _ = env.reset(seed=seed)
        rollout(env, watch, obs, 40)
    assert [len(r) for r in watch.records] == [30, 30]  # the strike's 30 steps, twice
