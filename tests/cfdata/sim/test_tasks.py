"""The environment on reaching, pick_and_place and stacking2 (the real CausalWorld): their
observations, their pretrained actors, and interventions on one named object each."""

import numpy as np
import pytest

from cfdata.base.errors import InterventionError
from cfdata.data.interventions import Intervention, Target
from cfdata.data.tasks import task_spec
from cfdata.sim.actors import PretrainedActor
from cfdata.sim.env import CausalWorldEnv
from cfdata.sim.rollout import rollout


@pytest.fixture(scope="module")
def stacking():
    e = CausalWorldEnv("stacking2", seed=0)
    yield e
    e.close()


@pytest.mark.parametrize("task", ["reaching", "pick_and_place", "stacking2"])
def test_each_task_steps_with_its_pretrained_actor(task):
    env = CausalWorldEnv(task, seed=0)
    try:
        obs, _ = env.reset()
        assert obs.shape == (task_spec(task).layout.dim,) and obs.dtype == np.float32
        r = rollout(env, PretrainedActor(task), obs, 5)
        assert r.observations.shape == (6, env.layout.dim)
        q = env.layout.slice("robot.joint_positions")
        assert np.abs(r.observations[-1, q] - r.observations[0, q]).max() > 1e-3  # it moved
    finally:
        env.close()


def test_each_block_of_stacking2_gets_its_own_mass_read_back_from_pybullet(stacking):
    masses = [
        Intervention(Target.BLOCK_MASS, 0.021, obj="tool_block_1"),
        Intervention(Target.BLOCK_MASS, 0.037, obj="tool_block_2"),
    ]
    stacking.reset(options={"interventions": masses})
    assert stacking.physical_value(Target.BLOCK_MASS, "tool_block_1") == (0.021,)
    assert stacking.physical_value(Target.BLOCK_MASS, "tool_block_2") == (0.037,)
    assert stacking.applied_value(Target.BLOCK_MASS) == (0.021,)  # the first block by default
    labels = [e.intervention.label for e in stacking.events]
    assert labels == ["tool_block_1.block_mass", "tool_block_2.block_mass"]
    assert all(e.accepted for e in stacking.events)


def test_an_intervention_without_an_object_is_on_the_tasks_first(stacking):
    stacking.reset(options={"interventions": [Intervention(Target.BLOCK_MASS, 0.03)]})
    (event,) = stacking.events
    assert event.intervention.obj == "tool_block_1" and event.accepted
    assert stacking.objects(Target.BLOCK_MASS) == ("tool_block_1", "tool_block_2")
    assert stacking.objects(Target.FLOOR_FRICTION) == (None,)


def test_stacking2s_goal_is_its_tower_and_moves_both_goal_blocks(stacking):
    lay = stacking.layout
    before, _ = stacking.reset(options={"interventions": []})
    tower = Intervention(Target.GOAL_POSE, (0.08, 1.0, 0.065, 0.3))
    obs, _ = stacking.reset(options={"interventions": [tower]})
    (event,) = stacking.events
    assert event.intervention.obj == "goal_tower" and event.accepted
    assert np.allclose(event.value_after, tower.value, atol=1e-6)
    variables = stacking.state_variables()
    low = np.asarray(variables["goal_block_1"]["cylindrical_position"])
    high = np.asarray(variables["goal_block_2"]["cylindrical_position"])
    assert np.allclose(low[:2], [0.08, 1.0], atol=1e-6) and np.allclose(high[:2], low[:2])
    assert np.isclose(low[2], 0.065 / 2) and np.isclose(high[2], 0.065 * 3 / 2)
    for goal in ("goal_block_1", "goal_block_2"):  # both goals moved in the observation too
        s = lay.slice(f"{goal}.cartesian_position")
        assert np.abs(obs[s] - before[s]).max() > 1e-3


def test_a_pose_on_one_block_moves_that_block_only(stacking):
    lay = stacking.layout
    before, _ = stacking.reset(options={"interventions": []})
    pose = Intervention(Target.BLOCK_POSE, (0.09, 2.0, 0.0325, 0.0), obj="tool_block_2")
    after = stacking.latch(pose)
    moved = lay.slice("tool_block_2.cartesian_position")
    kept = lay.slice("tool_block_1.cartesian_position")
    assert np.abs(after[moved] - before[moved]).max() > 1e-3
    np.testing.assert_array_equal(after[kept], before[kept])


def test_reaching_intervenes_on_one_fingertip_goal_and_has_no_block():
    env = CausalWorldEnv("reaching", seed=0)
    try:
        before, _ = env.reset(options={"interventions": []})
        goal = Intervention(Target.GOAL_POSE, (0.05, 0.5, 0.08, 0.0), obj="goal_120")
        after = env.latch(goal)
        changed = np.flatnonzero(np.abs(after - before) > 1e-6)
        s = env.layout.slice("goal_120.cartesian_position")
        assert set(changed) <= set(range(s.start, s.stop)) and len(changed)
        assert env.objects(Target.GOAL_POSE) == ("goal_60", "goal_120", "goal_300")
        with pytest.raises(InterventionError, match="no such object"):
            env.sample(Target.BLOCK_MASS)
    finally:
        env.close()


def test_pick_and_place_samples_goals_from_its_high_first_angle_range():
    env = CausalWorldEnv("pick_and_place", seed=0)
    try:
        for _ in range(10):
            goal = env.sample(Target.GOAL_POSE)
            assert -2.62 <= goal.value[1] <= -0.52  # CausalWorld gives [-0.52, -2.62]
        env.reset(options={"interventions": [goal]})
        assert env.events[-1].accepted
    finally:
        env.close()
