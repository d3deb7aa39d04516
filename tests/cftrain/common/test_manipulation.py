"""The manipulation check on the real CausalWorld, over every sub-step: the first sub-step's
difference against a hand computation on live states, a saturating action that the gain knob
cannot change, the effort cap that acts below the clip, the neutral adjustments that change
nothing, and the earlier once-a-step torque form that the first sub-step alone called the actor."""

import numpy as np
import pytest

from cfdata.data.layout import LAYOUT
from cfdata.sim.actors import PretrainedActor
from cfdata.sim.env import CausalWorldEnv
from cfdata.sim.rollout import rollout
from cftrain.common.agent import AgentPolicy, RandomResidual, Residual
from cftrain.common.knobs import KnobActor
from cftrain.common.manipulation import INERT, TOLERANCE, TorqueWatch, check, reference_of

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


def _watched(env, policy_of, kind, value, steps=20, seed=0, on="own"):
    obs, _ = env.reset(seed=seed)
    base = policy_of(obs)
    watch = TorqueWatch(KnobActor(base, kind, value), base, on=on)
    rollout(env, watch, obs, steps)
    return watch


def test_the_first_sub_steps_difference_is_the_controllers_formula_on_live_states(env):
    """The effort cap against the actor on pushing: at each step's first sub-step (both torques
    from the observed state) the recorded |dtau| / cap is CausalWorld's controller applied to the
    capped and to the actor's own torque, by hand."""
    c = env.controller()
    base = PretrainedActor("pushing")
    knob = KnobActor(base, "effort", 0.5)
    watch = TorqueWatch(knob, base)
    obs, _ = env.reset(seed=2)
    watch.begin(obs, {})
    env.torque_check = watch
    try:
        for _ in range(15):
            a = watch.act(obs)
            env.torque_hook = watch.hook
            q, qdot = c.state(obs)
            pd = c.pd(a, q, qdot)
            want = np.abs(
                c.applied(np.clip(pd, -0.5 * c.cap, 0.5 * c.cap), qdot) - c.applied(pd, qdot)
            )
            obs = env.step(a)[0]
            np.testing.assert_allclose(watch.records[-1][-1][0], want / c.cap, atol=1e-4)
    finally:
        env.torque_hook = env.torque_check = None
    assert check(watch.fractions())["changed_fraction"] > 0.5


def test_a_saturating_action_leaves_gain_inert_and_the_effort_cap_acts(env):
    fraction = {
        (kind, v): _watched(env, _FarTargets, kind, v).fractions()[0]
        for kind, v in [("gain", 0.5), ("gain", 3.0), ("scale", 0.8), ("effort", 0.5)]
    }
    assert fraction["gain", 0.5] < 0.05 and fraction["gain", 3.0] < 0.05
    assert fraction["scale", 0.8] < 0.05 and check([fraction["gain", 0.5]])["inert"]
    assert fraction["effort", 0.5] > 0.9 and not check([fraction["effort", 0.5]])["inert"]


def test_the_neutral_adjustments_change_no_torque_on_any_sub_step(env):
    """The neutral effort caps on every step's every sub-step (the neutral squeeze and lift act on
    no step, so their check has nothing to compare: their episodes are the actor's bit for bit,
    tests/cftrain/common/test_knobs.py)."""
    actor = PretrainedActor  # the actor of the task, a fresh one per watch
    for kind, v in [("effort", 1.0), ("approach", 1.0)]:
        watch = _watched(env, lambda o: actor("pushing"), kind, v, steps=60)
        assert len(watch.records[0]) > 0, kind
        assert watch.fractions() == [0.0] and watch.magnitudes() == [0.0], kind
    obs, _ = env.reset(seed=0)
    base = PretrainedActor("pushing")
    zero = TorqueWatch(_Zero(Residual(base, 1.0, "substep")), base)
    rollout(env, zero, obs, 60)
    assert len(zero.records[0]) == 60
    assert zero.fractions() == [0.0] and zero.magnitudes() == [0.0]


class _Zero:
    """A residual agent whose r is 0 on every step."""

    name = "zero"

    def __init__(self, residual: Residual) -> None:
        self.residual = residual

    @property
    def hook(self):
        return self.residual.hook

    def act(self, obs):
        return self.residual.combine(obs, np.zeros(9, np.float32))


def test_the_earlier_torque_form_at_zero_is_the_actor_on_the_first_sub_step_only(env):
    """The once-a-step torque residual at r = 0 holds the actor's error to two saturation errors:
    the first sub-step's torque is the actor's, the later ones are not."""
    obs, _ = env.reset(seed=0)
    base = PretrainedActor("pushing")
    zero = TorqueWatch(_Zero(Residual(base, 3.0, "torque")), base)
    rollout(env, zero, obs, 120)
    d = np.array(zero.records[0])  # (T, 3, 9)
    assert (d[:, 0] > TOLERANCE).mean() < 0.01
    assert (d[:, 1:] > TOLERANCE).mean() > 0.02


def test_the_check_is_the_median_over_episodes():
    r = check([0.1, 0.2, 0.9], [0.01, 0.02, 0.5])
    assert r["changed_fraction"] == pytest.approx(0.2) and r["inert"]
    assert r["torque_change"] == pytest.approx(0.02)
    assert not check([0.3, 0.3, 0.0])["inert"]


def test_a_check_on_the_actors_states_drives_as_the_actor(env):
    """``on="reference"``: the episode is the actor's (its actions sent), the knob probed."""
    obs, _ = env.reset(seed=0)
    base = PretrainedActor("pushing")
    watch = TorqueWatch(KnobActor(base, "effort", 0.5), base, on="reference")
    r = rollout(env, watch, obs, 30)
    np.testing.assert_array_equal(r.actions[5], base.act(r.observations[5]))
    assert watch.fractions()[0] > 0.5
    with pytest.raises(ValueError, match="own or reference"):
        TorqueWatch(base, base, on="agent")


def test_the_residual_agent_is_checked_against_its_base_actor(env):
    """Random residuals over the saturating actor: the target form (alpha 0.3) is inert; the
    sub-step form (alpha 1) changes the torque wherever r pulls against the saturated sign."""
    obs, _ = env.reset(seed=0)
    far = _FarTargets(obs)
    agent = AgentPolicy(None, residual=Residual(far, 0.3))
    assert reference_of(agent) is far and reference_of(KnobActor(far, "gain", 2.0)) is far
    fractions = {}
    for form, alpha in (("target", 0.3), ("substep", 1.0)):
        random = RandomResidual(far, alpha, seed=0, form=form)
        assert reference_of(random) is far
        watch = TorqueWatch(random, far)
        rollout(env, watch, env.reset(seed=0)[0], 20)
        fractions[form] = watch.fractions()[0]
    assert fractions["target"] < INERT < fractions["substep"]
    with pytest.raises(ValueError, match="residual form"):
        Residual(far, 0.3, "joints")


def test_a_watched_knob_starts_again_with_every_rolled_out_episode(env):
    """Through ``rollout`` (which tells an episodic policy where each episode starts) a watched
    strike knob counts its steps from each episode's start and each episode gets its record."""
    far = _FarTargets(env.reset(seed=0)[0])
    watch = TorqueWatch(KnobActor(far, "strike", 2.0), far)
    for seed in (1, 2):
        obs, _ = env.reset(seed=seed)
        rollout(env, watch, obs, 40)
    assert [len(r) for r in watch.records] == [30, 30]  # the strike's 30 steps, twice
