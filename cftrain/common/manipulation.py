"""The manipulation check: does an adjustment of the actor change what the motors receive?

CausalWorld's joint controller (``causal_world/envs/robot/trifinger.py``, action mode
``joint_positions``) turns a normalised action ``a`` into joint targets (the robot's action
bounds), then, at every simulation sub-step, into the torque pybullet receives:

    tau = clip(kp (target - q) - kv qdot, +-cap)    (compute_pd_control_torques, clipped)
    tau = clip(tau - kd qdot, +-cap)                  (_safety_torque_check's damping, clipped)

with ``kp`` the position gains, ``kv`` the velocity gains, ``kd`` the safety damping and ``cap``
the maximum motor torque. Once ``|target - q|`` passes ``cap / kp`` (0.036 rad) the torque is at
its cap whatever the target: an adjustment that moves a far target still farther, or nearer but
still far, changes nothing the motors feel.

:class:`Controller` holds those constants as read from a CausalWorld robot object (never
re-typed) and computes the applied torque of an action at a state, vectorised. The check compares
an adjusted policy with the unadjusted actor *on the same state* (the observation the adjusted
policy acts on, at the first sub-step of the step): a joint-step is **changed** when the two
torques differ by more than :data:`TOLERANCE` of the cap. The **changed fraction** of an episode
is the share of its joint-steps (steps x 9 joints) that are changed, over the steps where the
adjustment acts (a strike's first steps; every step for the others); a knob or an agent is
reported by the median over episodes, and one below :data:`INERT` is **inert**: it has no
authority over the motors, so a null result for it says nothing about the value of what it
could have used.

Example:
    >>> from cftrain.common.manipulation import Controller
    >>> import numpy as np
    >>> c = Controller(kp=np.full(9, 10.0), kv=np.zeros(9), kd=np.zeros(9), cap=0.36,
    ...                low=np.full(9, -1.0), high=np.full(9, 1.0),
    ...                obs_q=(np.full(9, -1.0), np.full(9, 1.0)), obs_qdot=np.full(9, 50.0))
    >>> q, qdot = np.zeros(9), np.zeros(9)
    >>> float(c.torque(np.full(9, 1.0), q, qdot)[0]), float(c.torque(np.full(9, 0.5), q, qdot)[0])
    (0.36, 0.36)
    >>> round(float(c.torque(np.full(9, 0.018), q, qdot)[0]), 6)  # below the cap: it acts
    0.18
"""

from __future__ import annotations

from dataclasses import dataclass, field
from functools import lru_cache

import numpy as np

from cfdata.data.layout import LAYOUT
from cfdata.sim.policy import Policy

#: A joint-step is changed when the torques differ by more than this share of the cap.
TOLERANCE = 0.01
#: A knob or agent whose median changed fraction is below this is inert.
INERT = 0.25

_Q = LAYOUT.slice("robot.joint_positions")
_QDOT = LAYOUT.slice("robot.joint_velocities")


@dataclass(frozen=True)
class Controller:
    """CausalWorld's joint-position controller: gains (9,), the torque cap, the joint target
    bounds (rad) an action in [-1, 1] maps onto, and the observation's normalisation of joint
    positions (low, high) and velocities (+- bound)."""

    kp: np.ndarray
    kv: np.ndarray
    kd: np.ndarray
    cap: float
    low: np.ndarray
    high: np.ndarray
    obs_q: tuple[np.ndarray, np.ndarray]
    obs_qdot: np.ndarray

    @classmethod
    def of(cls, robot) -> Controller:
        """The constants of a ``causal_world`` ``TriFingerRobot`` (``env._cw._robot``)."""
        actions = robot._robot_actions
        obs = robot._robot_observations
        arr = lambda x: np.array(x, np.float64)  # noqa: E731
        return cls(
            kp=arr(robot._position_gains),
            kv=arr(robot._velocity_gains),
            kd=arr(robot._safety_kd),
            cap=float(robot._max_motor_torque),
            low=arr(actions.low),
            high=arr(actions.high),
            obs_q=(
                arr(obs._lower_bounds["joint_positions"]),
                arr(obs._upper_bounds["joint_positions"]),
            ),
            obs_qdot=arr(obs._upper_bounds["joint_velocities"]),
        )

    @property
    def delta_sat(self) -> np.ndarray:
        """(9,) rad: the joint error at which the proportional torque reaches the cap."""
        return self.cap / self.kp

    def state(self, obs: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """Joint positions and velocities in rad and rad/s, each (..., 9), from normalised
        observations (..., D)."""
        obs = np.asarray(obs, np.float64)
        lo, hi = self.obs_q
        q = lo + (obs[..., _Q] + 1.0) / 2.0 * (hi - lo)
        return q, obs[..., _QDOT] * self.obs_qdot

    def target(self, action: np.ndarray) -> np.ndarray:
        """Joint targets in rad (..., 9) of normalised actions (..., 9), clipped as CausalWorld
        clips them."""
        a = np.clip(np.asarray(action, np.float64), -1.0, 1.0)
        return self.low + (a + 1.0) / 2.0 * (self.high - self.low)

    def normalise(self, target: np.ndarray) -> np.ndarray:
        """Joint targets in rad -> normalised actions (the inverse of :meth:`target`)."""
        return 2.0 * (np.asarray(target, np.float64) - self.low) / (self.high - self.low) - 1.0

    def capped(
        self, action: np.ndarray, obs: np.ndarray, e: float, extra: np.ndarray | float = 0.0
    ) -> np.ndarray:
        """``action`` (..., 9) with its joint error held to ``e`` saturation errors, then
        ``extra`` (..., 9) saturation errors added: on the step's first sub-step the controller
        asks ``clip(kp (target - q) - kv qdot, +-e cap) + extra cap`` of the motors (before its
        own clip). The velocity feedback is allowed for (the error is taken from
        ``q + kv qdot / kp``), so ``e`` and ``extra`` are shares of the cap whatever the joint's
        speed. Normalised, clipped to [-1, 1] (the joint range), float32."""
        q, qdot = self.state(obs)
        shift = self.kv * qdot / self.kp
        d = self.delta_sat
        err = np.clip(self.target(action) - q - shift, -e * d, e * d) + np.asarray(extra) * d
        return np.clip(self.normalise(q + shift + err), -1.0, 1.0).astype(np.float32)

    def torque(self, action: np.ndarray, q: np.ndarray, qdot: np.ndarray) -> np.ndarray:
        """The torque pybullet receives (..., 9) for ``action`` at joint state ``q``, ``qdot``
        (the first sub-step of the step)."""
        pd = self.kp * (self.target(action) - q) - self.kv * qdot
        tau = np.clip(pd, -self.cap, self.cap) - self.kd * qdot
        return np.clip(tau, -self.cap, self.cap)

    def changed(self, obs: np.ndarray, action: np.ndarray, reference: np.ndarray) -> np.ndarray:
        """(..., 9) bool: joint-steps where ``action`` and ``reference`` give torques that differ
        by more than :data:`TOLERANCE` of the cap, at the states of ``obs`` (..., D)."""
        q, qdot = self.state(obs)
        diff = np.abs(self.torque(action, q, qdot) - self.torque(reference, q, qdot))
        return diff > TOLERANCE * self.cap


@lru_cache(maxsize=1)
def controller() -> Controller:
    """The controller of CausalWorld's TriFinger, read from a robot built once per process (the
    same for pushing and picking)."""
    # gymnasium: imported where used, not at start-up
    from cfdata.sim.env import CausalWorldEnv

    env = CausalWorldEnv("pushing", seed=0)
    try:
        return Controller.of(env._cw._robot)
    finally:
        env.close()


def reference_of(policy) -> Policy | None:
    """The unadjusted actor a policy adjusts: a knob's ``base``, a residual agent's base actor
    (``reference``), or None."""
    ref = getattr(policy, "reference", None)
    return ref if ref is not None else getattr(policy, "base", None)


@dataclass
class TorqueWatch:
    """A policy that acts as ``policy`` does and records, at every step, which joints' applied
    torque differs from what ``reference`` (the unadjusted actor) would give on the same
    observation, on the steps where ``policy`` acts (its ``acting`` after each step, True when it
    has none: a strike knob acts on its first steps only). ``begin`` starts a new episode's
    record (and is passed on)."""

    policy: Policy
    reference: Policy
    control: Controller = field(default_factory=controller)
    records: list[list[np.ndarray]] = field(default_factory=list)

    def __post_init__(self) -> None:
        self.name = getattr(self.policy, "name", "watched")

    def begin(self, obs: np.ndarray, info: dict) -> None:
        self.records.append([])
        if hasattr(self.policy, "begin"):
            self.policy.begin(obs, info)
        if hasattr(self.reference, "begin"):
            self.reference.begin(obs, info)

    @property
    def episodes(self):
        """A privileged probe agent's episode encoder, passed on (``run_episode`` asks)."""
        return getattr(self.policy, "episodes", None)

    def start_episode(self, first_obs: np.ndarray, step, restart) -> np.ndarray:
        """An episode starts where the rollout tells the policy so: a probe agent's
        ``start_episode`` (it probes the episode and restarts it) is passed on, with a new
        record unless :meth:`begin` just made one; a policy without one is begun
        (:meth:`begin`), so that a knob's step count starts again."""
        inner = getattr(self.policy, "start_episode", None)
        if inner is None:
            if not self.records or self.records[-1]:
                self.begin(first_obs, {})
            return first_obs
        if not self.records or self.records[-1]:
            self.records.append([])
        return inner(first_obs, step, restart)

    def act(self, obs: np.ndarray) -> np.ndarray:
        if not self.records:
            self.records.append([])
        a = self.policy.act(obs)
        if getattr(self.policy, "acting", True):
            self.records[-1].append(self.control.changed(obs, a, self.reference.act(obs)))
        return a

    def fractions(self) -> list[float]:
        """The changed fraction of every episode watched so far (over the steps where the
        policy acts)."""
        return [float(np.mean(e)) if e else 0.0 for e in self.records]


def changed_fractions(
    policy: Policy,
    reference: Policy,
    episodes: list[np.ndarray],
    control: Controller | None = None,
) -> list[float]:
    """The changed fraction of ``policy`` against ``reference`` on recorded states: per episode
    (observations (T, D), the first one starting the episode) the share of joint-steps changed.
    The policy acts on the recorded states in order (a step-counting knob counts them), so the
    states are the recording's, not the adjusted policy's own."""
    watch = TorqueWatch(policy, reference, control or controller())
    for obs in episodes:
        watch.begin(obs[0], {})
        for o in obs:
            watch.act(o)
    return watch.fractions()


#: What :func:`check` gives a table of scores, beside the per-episode figures.
CHECK_KEYS = ("changed_fraction", "inert")


def check(fractions: list[float]) -> dict:
    """``changed_fraction`` (the median over episodes), the per-episode figures and ``inert``."""
    median = float(np.median(fractions)) if len(fractions) else None
    return {
        "changed_fraction": median,
        "changed_per_episode": [round(f, 4) for f in fractions],
        "inert": median is not None and median < INERT,
    }
