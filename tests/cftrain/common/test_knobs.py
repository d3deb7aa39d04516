"""The knobs on the real CausalWorld: the delay holds the robot still and then is the actor; the
approach cap acts until the block first moves and not after; each knob's identity value."""

import numpy as np
import pytest

from cfdata.data.layout import LAYOUT
from cfdata.sim.actors import PretrainedActor
from cfdata.sim.env import CausalWorldEnv
from cftrain.common.knobs import KnobActor, block_scale, identity, is_actor

_Q = LAYOUT.slice("robot.joint_positions")
_BLOCK = LAYOUT.slice("tool_block.cartesian_position")


@pytest.fixture(scope="module")
def run():
    """``run(knob, steps)`` -> (observations, the knob's actions, the actor's actions, acting)
    of one seeded pushing episode driven by the knob."""
    env = CausalWorldEnv("pushing", seed=0)
    base = PretrainedActor("pushing")

    def go(knob, steps):
        obs, info = env.reset(seed=3)
        knob.begin(obs, info)
        out = [], [], [], []
        for _ in range(steps):
            a = knob.act(obs)
            for seq, x in zip(out, (obs, a, base.act(obs), knob.acting), strict=True):
                seq.append(x)
            env.torque_hook = knob.hook
            obs = env.step(a)[0]
        env.torque_hook = None
        return tuple(np.array(x) for x in out)

    yield base, go
    env.close()


def test_a_delay_holds_still_then_is_the_actor(run):
    base, go = run
    obs, sent, own, acting = go(KnobActor(base, "delay", 5.0), 12)
    np.testing.assert_array_equal(sent[:5], obs[:5, _Q])
    np.testing.assert_array_equal(sent[5:], own[5:])
    assert acting[:5].all() and not acting[5:].any()


def test_the_approach_cap_acts_until_the_block_moves(run):
    base, go = run
    knob = KnobActor(base, "approach", 0.25)
    obs, sent, own, acting = go(knob, 80)
    moved = np.linalg.norm((obs[:, _BLOCK] - obs[0, _BLOCK]) * block_scale(), axis=1) > 0.002
    assert moved.any(), "the block never moved: no contact to test"
    first = int(np.argmax(moved))
    assert acting[:first].all() and not acting[first:].any()
    np.testing.assert_array_equal(sent, own)  # the cap acts on the torque, not the target
    assert not knob.hook.active  # after contact


def test_each_knob_names_the_value_that_is_the_actor():
    assert identity("delay") == 0.0 and identity("effort") == identity("gain") == 1.0
    assert is_actor("delay", 0.0) and not is_actor("delay", 1.0) and is_actor("approach", 1.0)
    with pytest.raises(ValueError, match="whole number"):
        KnobActor(None, "delay", 2.5)


class _Checked:
    """Wraps a knob's sub-step hook: ``check(sub, asked)`` on each sub-step as it runs (the
    world as the sub-step sees it), its answers kept."""

    def __init__(self, inner, check) -> None:
        self.inner, self.check = inner, check
        self.flags: list[bool] = []

    def torque(self, sub):
        asked = self.inner.torque(sub)
        self.flags.append(self.check(sub, np.asarray(asked, np.float64)))
        return asked


def _hooked(task: str, knob: KnobActor, steps: int, check, seed: int = 0) -> int:
    """Run ``knob`` on ``task`` with its hook recorded; ``check(sub, asked)`` at every sub-step
    (True where the knob pushed). Returns how many sub-steps pushed."""
    env = CausalWorldEnv(task, seed=0)
    try:
        obs, info = env.reset(seed=seed)
        knob.begin(obs, info)
        pushed = 0
        for _ in range(steps):
            a = knob.act(obs)
            env.torque_hook = checked = _Checked(knob.hook, check)
            obs = env.step(a)[0]
            assert len(checked.flags) == 3 and knob.acting == any(checked.flags)
            pushed += sum(checked.flags)
        return pushed
    finally:
        env.close()


def test_a_squeeze_adds_the_fingertip_force_through_the_jacobians_at_every_sub_step():
    """Picking with a 0.5 N squeeze: at every sub-step the torque asked is the actor's clipped
    torque, plus J(q)^T F for the tips within reach of the block's centre, F pointing at it;
    out of reach, the actor's own."""
    from cftrain.common.knobs import SQUEEZE_REACH

    base = PretrainedActor("picking")
    knob = KnobActor(base, "squeeze", 0.5)
    assert knob.hook is not None and not knob.needs_robot

    def check(sub, asked):
        to_block = sub.view.object_position("tool_block") - sub.view.tips()
        dist = np.linalg.norm(to_block, axis=1)
        near = dist < SQUEEZE_REACH
        force = 0.5 * to_block / dist[:, None] * near[:, None]
        want = sub.clipped + np.einsum("fkj,fk->j", sub.view.jacobians(sub.q), force)
        np.testing.assert_allclose(asked, want, atol=1e-12)
        return bool(near.any())

    assert _hooked("picking", knob, 120, check) > 0, "no fingertip came within reach"


def test_the_jacobian_moves_the_tip_as_pybullet_does():
    """A joint step moves each fingertip by J dq: the tips before and after one step, against
    the Jacobian at the midpoint."""
    env = CausalWorldEnv("pushing", seed=0)
    try:
        obs, _ = env.reset(seed=1)
        c, view = env.controller(), env.view()
        q0, tips0 = c.state(obs)[0], view.tips()
        obs = env.step(PretrainedActor("pushing").act(obs))[0]
        q1, tips1 = c.state(obs)[0], view.tips()
        jac = view.jacobians((q0 + q1) / 2)
        assert np.abs(q1 - q0).max() > 1e-3
        np.testing.assert_allclose(tips1 - tips0, jac @ (q1 - q0), atol=2e-5)
    finally:
        env.close()


def test_a_lift_cap_holds_back_tips_that_rise_too_fast_while_the_block_is_lifted():
    """Picking with the lift cap: before the block is lifted the actor's own torque; once it
    is, each tip rising faster than LIFT_FREE gets a downward force of k per m/s of the excess
    (J^T F on the clipped torque), at every sub-step, and the knob says it acts exactly then."""
    from cftrain.common.knobs import LIFT_FREE, LIFTED_M

    knob = KnobActor(PretrainedActor("picking"), "lift", 10.0)
    first: list[float] = []

    def check(sub, asked):
        height = float(sub.view.object_position("tool_block")[2])
        if not first:
            first.append(height)
        jac = sub.view.jacobians(sub.q)
        excess = np.maximum(jac[:, 2, :] @ sub.qdot - LIFT_FREE, 0.0)
        if height - first[0] < LIFTED_M or not excess.any():
            np.testing.assert_array_equal(asked, sub.clipped)
            return False
        np.testing.assert_allclose(
            asked, sub.clipped + jac[:, 2, :].T @ (-10.0 * excess), atol=1e-12
        )
        return True

    assert _hooked("picking", knob, 400, check) > 0, (
        "the block was never lifted with a tip rising fast"
    )


@pytest.mark.parametrize("task", ["pushing", "picking"])
def test_every_knob_and_the_residual_at_their_neutral_value_are_the_actor_bit_for_bit(task):
    """Observation for observation over 150 steps, through each adjustment's general path (its
    sub-step hook asking the clipped torque, or r = 0 added)."""
    from cfdata.sim.rollout import rollout
    from cftrain.common.agent import Residual

    env = CausalWorldEnv(task, seed=0)

    class Zero:
        name = "zero"

        def __init__(self) -> None:
            self.residual = Residual(PretrainedActor(task), 1.0, "substep")

        @property
        def hook(self):
            return self.residual.hook

        def act(self, obs):
            return self.residual.combine(obs, np.zeros(9, np.float32))

    try:
        obs, _ = env.reset(seed=4)
        actor = rollout(env, PretrainedActor(task), obs, 150).observations
        policies = [
            KnobActor(PretrainedActor(task), k, identity(k)) for k in ("effort", "squeeze", "lift")
        ]
        for policy in [*policies, Zero()]:
            assert policy.hook is not None
            obs, _ = env.reset(seed=4)
            if hasattr(policy, "begin"):
                policy.begin(obs, {})
            np.testing.assert_array_equal(rollout(env, policy, obs, 150).observations, actor)
    finally:
        env.close()


def test_the_earlier_squeeze_form_needs_the_world_and_pushes_once_a_step():
    """``form="step"``: the actor's action out of reach; in reach, its error held to one
    saturation error plus J^T F, computed from the observation."""
    from cftrain.common.knobs import SQUEEZE_REACH, block_position

    env = CausalWorldEnv("picking", seed=0)
    try:
        base = PretrainedActor("picking")
        knob = KnobActor(base, "squeeze", 0.5, form="step")
        assert knob.needs_robot and knob.hook is None and knob.name == "squeeze@step=0.5"
        with pytest.raises(RuntimeError, match="attach"):
            knob.act(env.reset(seed=0)[0])
        knob.attach(env)
        c, view = env.controller(), env.view()
        lo, hi = env.observation_bound("end_effector_positions")
        obs, info = env.reset(seed=0)
        knob.begin(obs, info)
        seen_near = False
        for _ in range(120):
            a, sent = base.act(obs), knob.act(obs)
            tips = (
                lo + (obs[LAYOUT.slice("robot.end_effector_positions")] + 1) / 2 * (hi - lo)
            ).reshape(3, 3)
            to_block = block_position(obs) - tips
            dist = np.linalg.norm(to_block, axis=1)
            if not (dist < SQUEEZE_REACH).any():
                np.testing.assert_array_equal(sent, a)
            else:
                seen_near = True
                force = 0.5 * to_block / dist[:, None] * (dist < SQUEEZE_REACH)[:, None]
                tau = np.einsum("fkj,fk->j", view.jacobians(c.state(obs)[0]), force)
                np.testing.assert_allclose(sent, c.capped(a, obs, 1.0, tau / c.cap), atol=1e-6)
            obs = env.step(sent)[0]
        assert seen_near
        with pytest.raises(ValueError, match="knob form"):
            KnobActor(base, "squeeze", 0.5, form="target")
    finally:
        env.close()
