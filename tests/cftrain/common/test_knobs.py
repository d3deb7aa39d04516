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
            obs = env.step(a)[0]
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
    obs, sent, own, acting = go(KnobActor(base, "approach", 0.25), 80)
    moved = np.linalg.norm((obs[:, _BLOCK] - obs[0, _BLOCK]) * block_scale(), axis=1) > 0.002
    assert moved.any(), "the block never moved: no contact to test"
    first = int(np.argmax(moved))
    assert acting[:first].all() and not acting[first:].any()
    assert not np.allclose(sent[:first], own[:first])
    np.testing.assert_array_equal(sent[first:], own[first:])


def test_each_knob_names_the_value_that_is_the_actor():
    assert identity("delay") == 0.0 and identity("effort") == identity("gain") == 1.0
    assert is_actor("delay", 0.0) and not is_actor("delay", 1.0) and is_actor("approach", 1.0)
    with pytest.raises(ValueError, match="whole number"):
        KnobActor(None, "delay", 2.5)


def test_a_squeeze_adds_the_fingertip_force_through_the_jacobians():
    """On picking's first steps (the tips far from the block: the actor's own action), then
    with tips in reach: the torque sent is the actor's held to one saturation error plus J^T F,
    F pointing from each tip in reach to the block's centre."""
    from cftrain.common.kinematics import Kinematics
    from cftrain.common.knobs import SQUEEZE_REACH, block_position
    from cftrain.common.manipulation import Controller

    env = CausalWorldEnv("picking", seed=0)
    try:
        base = PretrainedActor("picking")
        knob = KnobActor(base, "squeeze", 0.5)
        assert knob.needs_robot and not KnobActor(base, "squeeze", 0.0).needs_robot
        with pytest.raises(RuntimeError, match="attach"):
            knob.act(env.reset(seed=0)[0])
        knob.attach(env._cw._robot)
        kin, c = Kinematics.of(env._cw._robot), Controller.of(env._cw._robot)
        obs, info = env.reset(seed=0)
        knob.begin(obs, info)
        seen_near = False
        for _ in range(120):
            a, sent = base.act(obs), knob.act(obs)
            tips = kin.tips(obs[LAYOUT.slice("robot.end_effector_positions")])
            to_block = block_position(obs) - tips
            dist = np.linalg.norm(to_block, axis=1)
            q, qdot = c.state(obs)
            if not (dist < SQUEEZE_REACH).any():
                assert not knob.acting
                np.testing.assert_array_equal(sent, a)  # out of reach: the actor itself
            else:
                seen_near = True
                assert knob.acting
                force = 0.5 * to_block / dist[:, None] * (dist < SQUEEZE_REACH)[:, None]
                tau = np.einsum("fkj,fk->j", kin.jacobians(q), force)
                np.testing.assert_allclose(sent, c.capped(a, obs, 1.0, tau / c.cap), atol=1e-6)
                assert np.abs(tau).max() > 0.01  # half a newton at a lever of centimetres
            obs = env.step(sent)[0]
        assert seen_near, "no fingertip came within reach of the block"
    finally:
        env.close()


def test_the_jacobian_moves_the_tip_as_pybullet_does():
    """A small joint step moves each fingertip by J dq (finite difference on the robot)."""
    import pybullet

    from cftrain.common.kinematics import Kinematics
    from cftrain.common.manipulation import Controller

    env = CausalWorldEnv("pushing", seed=0)
    try:
        obs, _ = env.reset(seed=1)
        kin, c = Kinematics.of(env._cw._robot), Controller.of(env._cw._robot)
        q, _ = c.state(obs)
        dq = np.full(9, 1e-4)

        def tips(at):
            for j, x in zip(kin.joints, at, strict=True):
                pybullet.resetJointState(kin.body, j, float(x), physicsClientId=kin.client)
            return np.array(
                [
                    pybullet.getLinkState(
                        kin.body, link, computeForwardKinematics=True, physicsClientId=kin.client
                    )[0]
                    for link in (5, 10, 15)
                ]
            )

        moved = tips(q + dq) - tips(q)
        np.testing.assert_allclose(moved, kin.jacobians(q) @ dq, atol=2e-7)
    finally:
        env.close()


def test_a_lift_cap_holds_back_tips_that_rise_too_fast_while_the_block_is_lifted():
    """Picking with the lift cap: before the block is lifted the actor's own action; once it
    is, each tip rising faster than LIFT_FREE gets a downward force of k per m/s of the excess
    (J^T F through the margin), and the knob says it acts exactly then."""
    from cftrain.common.kinematics import Kinematics
    from cftrain.common.knobs import LIFT_FREE, LIFTED_M, block_position
    from cftrain.common.manipulation import Controller

    env = CausalWorldEnv("picking", seed=0)
    try:
        base = PretrainedActor("picking")
        knob = KnobActor(base, "lift", 10.0)
        knob.attach(env._cw._robot)
        kin, c = Kinematics.of(env._cw._robot), Controller.of(env._cw._robot)
        obs, info = env.reset(seed=0)
        knob.begin(obs, info)
        first, acted = block_position(obs)[2], 0
        for _ in range(400):
            a, sent = base.act(obs), knob.act(obs)
            q, qdot = c.state(obs)
            jac = kin.jacobians(q)
            excess = np.maximum(jac[:, 2, :] @ qdot - LIFT_FREE, 0.0)
            if block_position(obs)[2] - first < LIFTED_M or not excess.any():
                assert not knob.acting
                np.testing.assert_array_equal(sent, a)
            else:
                acted += 1
                assert knob.acting
                tau = jac[:, 2, :].T @ (-10.0 * excess)
                np.testing.assert_allclose(sent, c.capped(a, obs, 1.0, tau / c.cap), atol=1e-6)
            obs = env.step(sent)[0]
        assert acted > 0, "the block was never lifted with a tip rising fast"
    finally:
        env.close()
