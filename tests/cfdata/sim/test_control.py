"""The one hook into CausalWorld's sub-step loop, on the real simulator: a hook that asks the
controller's own torque is CausalWorld's step bit for bit; every sub-step's torque is the
controller's formula of the hook's answer at that sub-step's state; a probe restores the world
and sees the same torque for the same action; the evaluation pipeline steps through the hook."""

import numpy as np
import pytest

from cfdata.data.layout import LAYOUT
from cfdata.sim.actors import PretrainedActor
from cfdata.sim.control import Controller, SubStep, probe_torques, raw_world
from cfdata.sim.env import CausalWorldEnv

_QDOT = LAYOUT.slice("robot.joint_velocities")


class _Own:
    """Asks the controller's own torque (CausalWorld's step)."""

    def torque(self, sub: SubStep) -> np.ndarray:
        return sub.pd


class _Recorder:
    """Asks ``inner``'s torque (or the controller's own) and keeps every sub-step with it."""

    def __init__(self, inner=None) -> None:
        self.inner = inner
        self.seen: list[tuple[SubStep, np.ndarray]] = []

    def torque(self, sub: SubStep) -> np.ndarray:
        asked = sub.pd if self.inner is None else self.inner.torque(sub)
        self.seen.append((sub, np.asarray(asked, np.float64)))
        return asked


def _episode(task: str, hook=None, steps: int = 120, seed: int = 1) -> np.ndarray:
    env = CausalWorldEnv(task, seed=3)
    actor = PretrainedActor(task)
    try:
        env.torque_hook = hook
        obs, _ = env.reset(seed=seed)
        out = [obs]
        for _ in range(steps):
            obs = env.step(actor.act(obs))[0]
            out.append(obs)
        return np.array(out)
    finally:
        env.close()


@pytest.mark.parametrize("task", ["pushing", "picking"])
def test_a_hook_asking_the_controllers_own_torque_is_causal_worlds_step_bit_for_bit(task):
    own = _episode(task)
    np.testing.assert_array_equal(_episode(task, _Own()), own)
    assert np.abs(own[1:, _QDOT]).max() > 0  # the robot moved


def test_every_sub_step_sends_the_safety_check_of_what_the_hook_asked():
    """A random torque asked at each sub-step of live picking steps: pybullet receives
    ``clip(clip(asked) - kd qdot)`` at the sub-step's own velocity, and each sub-step starts in
    the state the last one left (three per step)."""
    rng = np.random.default_rng(0)

    class Random:
        def torque(self, sub):
            return rng.uniform(-0.6, 0.6, 9)

    env = CausalWorldEnv("picking", seed=0)
    try:
        rec = _Recorder(Random())
        env.torque_hook = rec
        c = env.controller()
        obs, _ = env.reset(seed=0)
        actor = PretrainedActor("picking")
        for _ in range(10):
            rec.seen.clear()
            a = actor.act(obs)
            obs = env.step(a)[0]
            assert [s.k for s, _ in rec.seen] == [0, 1, 2]
            for row, (sub, asked) in zip(env.last_torques, rec.seen, strict=True):
                np.testing.assert_allclose(sub.pd, c.pd(a, sub.q, sub.qdot), atol=1e-9)
                np.testing.assert_array_equal(sub.target, c.target(a))
                np.testing.assert_allclose(row, c.applied(asked, sub.qdot), atol=1e-12)
            assert not np.array_equal(rec.seen[0][0].q, rec.seen[2][0].q)
        q, qdot = c.state(obs)
        state = raw_world(env)._robot.get_latest_full_state()
        np.testing.assert_allclose(q, state["positions"], atol=1e-5)
    finally:
        env.close()


def test_the_controller_is_causal_worlds_own():
    env = CausalWorldEnv("pushing", seed=0)
    try:
        c = Controller.of(env)
        np.testing.assert_array_equal(c.kp, env.controller().kp)
        assert c.cap == pytest.approx(0.36) and np.all(c.kp == 10.0)
        assert np.allclose(c.delta_sat, 0.036)
    finally:
        env.close()


def test_a_probe_restores_the_world_and_sees_the_same_torques_for_the_same_action():
    """The probe's first sub-step is exact; over a whole picking episode the same action probed
    beside itself differs by more than 1% of the cap on under 0.5% of joint-sub-steps."""

    class SameAction:
        def __init__(self) -> None:
            self.diffs: list[np.ndarray] = []
            self.action = None

        def pending(self):
            return self.action, None

        def record(self, sent, probed):
            self.diffs.append(np.abs(sent - probed))

    env = CausalWorldEnv("picking", seed=3)
    actor = PretrainedActor("picking")
    try:
        check = SameAction()
        env.torque_check = check
        obs, _ = env.reset(seed=1)
        import pybullet

        client = raw_world(env)._robot._pybullet_client_full_id

        def pose():  # what pybullet itself holds: every body's pose and velocity
            return [
                (
                    *pybullet.getBasePositionAndOrientation(b, physicsClientId=client),
                    *pybullet.getBaseVelocity(b, physicsClientId=client),
                )
                for b in range(pybullet.getNumBodies(physicsClientId=client))
            ]

        held = pose()
        before = raw_world(env)._robot.get_latest_full_state()["positions"].copy()
        sent = probe_torques(raw_world(env), actor.act(obs), None)
        assert pose() == held
        np.testing.assert_array_equal(
            raw_world(env)._robot.get_latest_full_state()["positions"], before
        )
        assert sent.shape == (3, 9)
        for _ in range(300):
            check.action = actor.act(obs)
            obs = env.step(check.action)[0]
        d = np.array(check.diffs) / env.controller().cap  # (T, 3, 9)
        assert d.shape == (300, 3, 9)
        assert d[:, 0].max() == 0.0
        assert (d > 0.01).mean() < 0.005
    finally:
        env.close()


def test_the_evaluation_pipeline_steps_through_the_policys_hook():
    """CausalWorld's own pipeline with a hook that halves every torque: the pipeline's episode
    follows the hook (the robot slower than the actor's); without one it is the pipeline's."""
    from cfdata.sim.pipeline import episode_pipeline
    from cfdata.sim.world import WorldSpec, benchmark

    class Halved:
        name = "halved"

        def __init__(self) -> None:
            self.actor = PretrainedActor("pushing")
            self.calls = 0

        def act(self, obs):
            return self.actor.act(np.asarray(obs, np.float32))

        @property
        def hook(self):
            return self

        def torque(self, sub):
            self.calls += 1
            return sub.clipped * 0.5

    spec = WorldSpec("pushing")
    kwargs = {
        "evaluation_protocols": benchmark("pushing")["evaluation_protocols"][:1],
        "task_params": spec.task_params(),
        "world_params": spec.world_params(),
        "initial_seed": 0,
    }
    policy = Halved()
    scores = {}
    for name, adjusted in (("halved", policy), ("actor", None)):
        np.random.seed(0)
        pipeline = episode_pipeline(adjusted=adjusted, **kwargs)
        out = pipeline.evaluate_policy(policy.act, fraction=1 / 200)
        scores[name] = out[kwargs["evaluation_protocols"][0].get_name()]
    assert policy.calls == 3 * 834
    assert scores["halved"]["mean_full_integrated_fractional_success"] != pytest.approx(
        scores["actor"]["mean_full_integrated_fractional_success"], abs=1e-6
    )
