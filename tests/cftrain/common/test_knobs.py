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
