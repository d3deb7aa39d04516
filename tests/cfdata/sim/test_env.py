import numpy as np
import pytest
from stable_baselines3.common.env_checker import check_env

from cfdata.base.errors import InterventionError
from cfdata.data import interventions as ivs
from cfdata.data.interventions import Intervention, Scope, Target
from cfdata.data.layout import LAYOUT
from cfdata.sim.actors import PretrainedActor, RandomActor
from cfdata.sim.env import CausalWorldEnv
from cfdata.sim.rollout import rollout


@pytest.fixture(scope="module")
def env():
    e = CausalWorldEnv("pushing", seed=0)
    yield e
    e.close()


def test_sb3_check_env_passes_and_observations_are_float32(env):
    check_env(env, warn=False)
    obs, info = env.reset(seed=1)
    assert obs.dtype == np.float32 and obs.shape == (LAYOUT.dim,)


def test_time_limit_is_a_truncation_at_834_steps(env):
    obs, _ = env.reset()
    actor = RandomActor(0)
    steps, truncated = 0, False
    while not truncated and steps < 2000:
        obs, r, terminated, truncated, info = env.step(actor.act(obs))
        steps += 1
    assert steps == 834 and truncated and not terminated
    assert 0.0 <= info["fractional_success"] <= 1.0


def _episode(env, actor, interventions):
    obs, _ = env.reset(options={"interventions": interventions})
    return rollout(env, actor, obs, 40).observations


def test_fast_reset_is_bit_identical_to_causalworlds_reloading_reset():
    fast, slow = CausalWorldEnv(seed=0), CausalWorldEnv(seed=0, fast_reset=False)
    actor = PretrainedActor("pushing")
    ivs = [
        Intervention(Target.BLOCK_MASS, 0.04),
        Intervention(Target.FLOOR_FRICTION, 0.35),
        Intervention(Target.GOAL_POSE, (0.09, 2.0, 0.0325, 1.0)),
    ]
    for _ in range(2):  # the second episode follows a reset of each kind
        np.testing.assert_array_equal(_episode(fast, actor, ivs), _episode(slow, actor, ivs))
    fast.close()
    slow.close()


def test_confounders_are_unobserved_but_change_the_dynamics(env):
    actor = PretrainedActor("pushing")
    light = _episode(env, actor, [Intervention(Target.BLOCK_MASS, 0.015)])
    heavy = _episode(env, actor, [Intervention(Target.BLOCK_MASS, 0.045)])
    np.testing.assert_array_equal(light[0], heavy[0])
    block = LAYOUT.slice("tool_block.cartesian_position")
    assert np.abs(light[:, block] - heavy[:, block]).max() > 1e-4


def test_out_of_space_intervention_raises_and_changes_nothing(env):
    obs, _ = env.reset(options={"interventions": []})
    mass = env.state_variables()["tool_block"]["mass"]
    with pytest.raises(InterventionError, match="outside space A"):
        env.latch(Intervention(Target.BLOCK_MASS, 0.09))
    assert env.state_variables()["tool_block"]["mass"] == mass
    with pytest.raises(InterventionError, match="step-scope"):
        env.intervene(Intervention(Target.BLOCK_MASS, 0.02))


def test_mid_episode_intervention_moves_the_goal_and_is_recorded(env):
    obs, _ = env.reset(options={"interventions": []})
    for _ in range(3):
        obs, *_ = env.step(np.zeros(9, np.float32))
    iv = Intervention(Target.GOAL_POSE, (0.1, 0.5, 0.0325, 0.0), scope=Scope.STEP, step=3)
    after = env.intervene(iv)
    goal = LAYOUT.slice("goal_block.cartesian_position")
    assert not np.array_equal(after[goal], obs[goal])
    ev = env.events[-1]
    assert ev.accepted and ev.episode_step == 3
    np.testing.assert_allclose(ev.value_after[:2], iv.value[:2], atol=1e-6)


def test_latched_interventions_survive_reset_and_options_replace_them(env):
    env.reset(options={"interventions": [Intervention(Target.BLOCK_MASS, 0.03)]})
    env.reset()
    assert env.state_variables()["tool_block"]["mass"] == pytest.approx(0.03)
    env.reset(options={"interventions": []})
    assert env.state_variables()["tool_block"]["mass"] == pytest.approx(0.02)


@pytest.mark.parametrize("task", ["pushing", "picking"])
def test_the_stage_variables_hold_every_targets_value_as_the_full_state_does(task):
    """Interventions read their before and after values from the stage's variables alone: the
    same values as from every state variable, for every target, after a latch and mid-episode."""
    env = CausalWorldEnv(task, seed=3)
    try:
        env.reset(options={"interventions": [env.sample(t) for t in Target]})
        for _ in range(5):
            env.step(env.action_space.sample())
        for variables in (env.state_variables(), env._stage_variables()):
            assert set(variables) >= {"tool_block", "goal_block", "floor_friction"}
        full, stage = env.state_variables(), env._stage_variables()
        for target in Target:
            assert ivs.current_value(target, stage) == ivs.current_value(target, full)
    finally:
        env.close()


def test_seeded_reset_makes_sampling_reproducible(env):
    env.reset(seed=5)
    a = env.sample(Target.GOAL_POSE)
    env.reset(seed=5)
    assert env.sample(Target.GOAL_POSE) == a


@pytest.mark.parametrize(
    "targets",
    [
        (Target.BLOCK_MASS, Target.FLOOR_FRICTION, Target.GOAL_POSE),
        (Target.BLOCK_MASS, Target.FLOOR_FRICTION, Target.GOAL_POSE, Target.BLOCK_POSE),
        (Target.GOAL_POSE, Target.BLOCK_MASS),
    ],
)
def test_a_reset_latching_in_groups_equals_latching_one_by_one(targets):
    """reset(options=...) latches interventions on different objects in one CausalWorld call
    and skips the reset that would follow: the world, its events and a rollout from it are bit
    for bit those of one latch per intervention and a final reset."""
    grouped, single = CausalWorldEnv(seed=0), CausalWorldEnv(seed=0)
    actor = PretrainedActor("pushing")
    items = [grouped.sample(t) for t in targets]
    obs_g, _ = grouped.reset(options={"interventions": items})
    single._cw.reset_default_state()
    for iv in items:
        single.latch(iv)
    obs_s = single._cw.reset().astype(np.float32)
    np.testing.assert_array_equal(obs_g, obs_s)
    assert grouped.events == single.events and [e.intervention for e in grouped.events] == items
    ra, rb = rollout(grouped, actor, obs_g, 20), rollout(single, actor, obs_s, 20)
    np.testing.assert_array_equal(ra.observations, rb.observations)
    np.testing.assert_array_equal(ra.rewards, rb.rewards)


def test_an_item_out_of_space_is_refused_before_anything_is_latched(env):
    env.reset(options={"interventions": [env.sample(Target.BLOCK_MASS)]})
    start, events = env.snapshot_start(), list(env.events)
    sunk = Intervention(Target.GOAL_POSE, (0.0, 0.0, -0.5, 0.0), space=env.space)
    with pytest.raises(InterventionError):
        env._latch_all([env.sample(Target.FLOOR_FRICTION), sunk])
    assert env.events == events
    assert str(env.snapshot_start()) == str(start)


def test_mass_and_friction_are_read_back_from_pybullet_and_a_stored_only_value_is_refused(env):
    import pybullet

    mass = Intervention(Target.BLOCK_MASS, (0.03,), Scope.START)
    env.reset(options={"interventions": [mass]})
    assert env.physical_value(Target.BLOCK_MASS) == (0.03,)
    assert env.applied_value(Target.BLOCK_MASS) == (0.03,)
    assert env.applied_value(Target.FLOOR_FRICTION) == env.physical_value(Target.FLOOR_FRICTION)
    block = env._cw._stage.get_rigid_objects()["tool_block"]
    block._mass = 0.04  # CausalWorld's stored copy says 0.04, pybullet still holds 0.03
    with pytest.raises(InterventionError, match="stores block_mass=\\[0.04\\] but pybullet holds"):
        env.applied_value(Target.BLOCK_MASS)
    pybullet.changeDynamics(
        block._block_ids[0], -1, mass=0.04, physicsClientId=block._pybullet_client_ids[0]
    )
    assert env.applied_value(Target.BLOCK_MASS) == (0.04,)
    env.reset(options={"interventions": []})  # the shared environment back to its defaults


@pytest.mark.parametrize("unchecked", [True, False])
def test_a_value_pybullet_does_not_hold_after_a_latch_is_refused(env, monkeypatch, unchecked):
    """Both latching paths: the read-back must equal the request."""
    monkeypatch.setattr(CausalWorldEnv, "unchecked", unchecked)
    real = env.physical_value
    monkeypatch.setattr(env, "physical_value", lambda t, obj=None: (real(t, obj)[0] + 0.01,))
    mass = Intervention(Target.BLOCK_MASS, (0.03,), Scope.START)
    with pytest.raises(InterventionError, match="not applied"):
        env.reset(options={"interventions": [mass]})
    assert not env.events[-1].accepted
    monkeypatch.undo()
    env.reset(options={"interventions": []})
