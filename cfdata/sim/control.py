"""CausalWorld's joint controller at every simulation sub-step, and the one hook into it.

In action mode ``joint_positions`` CausalWorld turns a normalised action into joint targets (the
robot's action bounds) and holds them for the step's :data:`cfdata.data.tasks.SKIP_FRAME`
sub-steps of 4 ms; at each sub-step ``k`` it computes, from the state the sub-step starts in,

    pd_k  = kp (target - q_k) - kv qdot_k                   (compute_pd_control_torques)
    tau_k = clip(clip(pd_k, +-cap) - kd qdot_k, +-cap)      (send_torque_commands' safety check)

and pybullet receives ``tau_k``. A :class:`TorqueHook` replaces ``pd_k`` by what its
``torque(sub)`` returns, ``sub`` the :class:`SubStep` (``k``, ``q_k``, ``qdot_k``, the target,
``pd_k``, the controller's constants and a view of the world's kinematics and objects); the
safety check is applied after it as CausalWorld applies it, so no hook passes the cap. A hook
that returns ``sub.pd`` is CausalWorld's own step, bit for bit (tested observation for
observation): :func:`step` runs this loop through CausalWorld's own robot methods
(``compute_pd_control_torques``, ``send_torque_commands``, ``step_simulation``) and then
CausalWorld's ``step`` with its actions disabled, which computes the observation, reward and
information as it always does.

:func:`probe_torques` is the exact manipulation check's other half: the torques pybullet would
receive on every sub-step for another action and hook from the same state (every physics
client's state saved, the loop run, the state restored).

Example:
    >>> import numpy as np
    >>> from cfdata.sim.control import Controller
    >>> c = Controller(kp=np.full(9, 10.0), kv=np.zeros(9), kd=np.zeros(9), cap=0.36,
    ...                low=np.full(9, -1.0), high=np.full(9, 1.0),
    ...                obs_q=(np.full(9, -1.0), np.full(9, 1.0)), obs_qdot=np.full(9, 50.0))
    >>> q, qdot = np.zeros(9), np.zeros(9)
    >>> float(c.torque(np.full(9, 1.0), q, qdot)[0]), float(c.torque(np.full(9, 0.5), q, qdot)[0])
    (0.36, 0.36)
    >>> round(float(c.torque(np.full(9, 0.018), q, qdot)[0]), 6)  # below the cap: it acts
    0.18
    >>> float(c.applied(np.full(9, 2.0), np.zeros(9))[0])  # the safety check's clip
    0.36
"""

from __future__ import annotations

import weakref
from dataclasses import dataclass, field
from functools import cached_property, lru_cache
from typing import Any, Protocol, runtime_checkable

import numpy as np

from cfdata.data.layout import LAYOUT

_Q = LAYOUT.slice("robot.joint_positions")
_QDOT = LAYOUT.slice("robot.joint_velocities")
#: pybullet link indices of the fingertips (CausalWorld's ``_compute_end_effector_positions``).
TIP_LINKS = (5, 10, 15)


def raw_world(env: Any) -> Any:
    """The ``causal_world`` ``CausalWorld`` under ``env``: a :class:`cfdata.sim.env.CausalWorldEnv`,
    a gymnasium wrapper of one, a ``CausalWorld`` or an (old gym) wrapper of one, such as the
    evaluation pipeline's."""
    inner = env.unwrapped
    return getattr(inner, "_cw", inner)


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
    def of(cls, env: Any) -> Controller:
        """The constants of the robot of ``env`` (anything :func:`raw_world` takes), read from
        CausalWorld, never re-typed."""
        robot = raw_world(env)._robot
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
        """The earlier, once-a-step form of an adjustment: ``action`` (..., 9) with its joint
        error held to ``e`` saturation errors, then ``extra`` (..., 9) saturation errors added,
        so that on the step's *first* sub-step the controller asks
        ``clip(kp (target - q) - kv qdot, +-e cap) + extra cap`` of the motors (its later
        sub-steps recompute the torque from the moving state). The velocity feedback is allowed
        for (the error is taken from ``q + kv qdot / kp``). Normalised, clipped to [-1, 1] (the
        joint range), float32."""
        q, qdot = self.state(obs)
        shift = self.kv * qdot / self.kp
        d = self.delta_sat
        err = np.clip(self.target(action) - q - shift, -e * d, e * d) + np.asarray(extra) * d
        return np.clip(self.normalise(q + shift + err), -1.0, 1.0).astype(np.float32)

    def pd(self, action: np.ndarray, q: np.ndarray, qdot: np.ndarray) -> np.ndarray:
        """``kp (target - q) - kv qdot`` (..., 9): the torque the controller asks for before its
        safety check."""
        return self.kp * (self.target(action) - q) - self.kv * qdot

    def applied(self, asked: np.ndarray, qdot: np.ndarray) -> np.ndarray:
        """CausalWorld's safety check: the torque pybullet receives (..., 9) when ``asked`` is
        asked of the motors at joint velocities ``qdot``."""
        tau = np.clip(asked, -self.cap, self.cap) - self.kd * qdot
        return np.clip(tau, -self.cap, self.cap)

    def torque(self, action: np.ndarray, q: np.ndarray, qdot: np.ndarray) -> np.ndarray:
        """The torque pybullet receives (..., 9) for ``action`` with no hook, at joint state
        ``q``, ``qdot`` (the state a sub-step starts in)."""
        return self.applied(self.pd(action, q, qdot), qdot)


@lru_cache(maxsize=1)
def controller() -> Controller:
    """The controller of CausalWorld's TriFinger, read from a robot built once per process (the
    same for every task)."""
    # CausalWorld: imported where used, not at start-up
    from cfdata.sim.world import WorldSpec

    world = WorldSpec("pushing").build(seed=0)
    try:
        return Controller.of(world)
    finally:
        world.close()


class WorldView:
    """What a hook may read of the world during a sub-step: the fingertips' Jacobians and
    positions and an object's position, all from pybullet as it stands."""

    def __init__(self, world: Any) -> None:
        self._world = world

    @cached_property
    def _client(self) -> int:
        robot = self._world._robot  # the client CausalWorld reads the robot's state from
        client = robot._pybullet_client_full_id
        return robot._pybullet_client_w_o_goal_id if client is None else client

    def tips(self) -> np.ndarray:
        """(3, 3) the fingertips' positions in metres (CausalWorld's end-effector positions)."""
        state = self._world._robot.get_latest_full_state()
        return np.asarray(state["end_effector_positions"], np.float64).reshape(3, 3)

    def jacobians(self, q: np.ndarray) -> np.ndarray:
        """(3, 3, 9): each fingertip's linear Jacobian (metres per radian) at joint positions
        ``q`` (9,) rad, from pybullet's ``calculateJacobian`` on the robot's own model."""
        return jacobians(self._client, self._world._robot._revolute_joint_ids, q)

    def object_position(self, name: str = "tool_block") -> np.ndarray:
        """(3,) the centre of object ``name`` in metres, in the frame of :meth:`tips`."""
        return np.asarray(self._world._stage.get_object_state(name, "cartesian_position"))

    def touching(self, name: str = "tool_block") -> bool:
        """Whether the robot is in contact with object ``name`` (CausalWorld's own test)."""
        block = self._world._stage.get_rigid_objects()[name]
        return bool(self._world._robot.is_in_contact_with_block(block))


def jacobians(client: int, joints, q: np.ndarray) -> np.ndarray:
    """(3, 3, 9): the fingertips' linear Jacobians at ``q`` (9,) rad in physics client
    ``client``."""
    # pybullet: imported where used, not at start-up
    import pybullet
    from causal_world.configs.world_constants import WorldConstants

    q = [float(x) for x in q]
    zeros = [0.0] * len(q)
    out = np.empty((len(TIP_LINKS), 3, len(q)))
    for i, link in enumerate(TIP_LINKS):
        linear, _ = pybullet.calculateJacobian(
            WorldConstants.ROBOT_ID, link, [0.0, 0.0, 0.0], q, zeros, zeros, physicsClientId=client
        )
        out[i] = np.asarray(linear)
    return out


@dataclass(frozen=True)
class SubStep:
    """One sub-step as a hook sees it: its index ``k`` in the step, the joint state it starts
    in (``q``, ``qdot``, rad and rad/s, (9,)), the step's joint ``target`` (rad, (9,)), the
    controller's own ``pd`` torque for it (9,), the ``control`` constants and a ``view`` of
    the world (:class:`WorldView`)."""

    k: int
    q: np.ndarray
    qdot: np.ndarray
    target: np.ndarray
    pd: np.ndarray
    control: Controller
    view: WorldView = field(repr=False)

    @property
    def clipped(self) -> np.ndarray:
        """``clip(pd, +-cap)``: the controller's torque before its damping."""
        return np.clip(self.pd, -self.control.cap, self.control.cap)


@runtime_checkable
class TorqueHook(Protocol):
    """``torque(sub) -> (9,)``: what the controller asks of the motors on sub-step ``sub``
    instead of ``sub.pd`` (CausalWorld's safety check applied after it)."""

    def torque(self, sub: SubStep) -> np.ndarray: ...


@runtime_checkable
class TorqueCheck(Protocol):
    """What a step checks against: ``pending()`` gives the other action and hook to probe on
    this step's state (None: nothing to probe), ``record(sent, probed)`` takes both torques,
    (S, 9) each."""

    def pending(self) -> tuple[np.ndarray, TorqueHook | None] | None: ...

    def record(self, sent: np.ndarray, probed: np.ndarray) -> None: ...


def step_robot(world: Any, action: np.ndarray, hook: TorqueHook | None) -> np.ndarray:
    """CausalWorld's ``apply_action`` (joint positions) with ``hook`` asked at every sub-step
    (``sub.pd`` unchanged where it is None); returns the torques pybullet received (S, 9)."""
    robot = world._robot
    if robot._action_mode != "joint_positions":
        raise ValueError(
            f"sub-step hooks need action mode joint_positions, not {robot._action_mode}"
        )
    control = _control_of(world)
    view = WorldView(world)
    robot._control_index += 1
    clipped = robot._robot_actions.clip_action(action)
    target = (
        robot._robot_actions.denormalize_action(clipped) if robot._normalize_actions else clipped
    )
    robot._last_applied_joint_positions = target
    sent = np.empty((robot._skip_frame, len(robot._revolute_joint_ids)))
    for k in range(robot._skip_frame):
        asked = robot.compute_pd_control_torques(target)
        if hook is not None:
            state = robot.get_latest_full_state()
            sub = SubStep(k, state["positions"], state["velocities"], target, asked, control, view)
            asked = hook.torque(sub)
        sent[k] = robot.send_torque_commands(desired_torque_commands=asked)
        robot.step_simulation()
    robot._last_action = action
    robot._last_clipped_action = clipped
    return sent


def step(
    env: Any, action: np.ndarray, hook: TorqueHook | None = None, check: TorqueCheck | None = None
) -> tuple[tuple, np.ndarray | None]:
    """One step of ``env`` (a ``CausalWorld`` or an old-gym wrapper of one, as the evaluation
    pipeline's) with ``hook`` at every sub-step; with a ``check``, the torques of its pending
    action and hook probed first on the same state (:func:`probe_torques`) and both handed to
    it. Returns ``env.step``'s 4-tuple and the torques sent (S, 9) (None when neither a hook
    nor a check was given: CausalWorld's own step)."""
    if hook is None and check is None:
        return env.step(action), None
    world = raw_world(env)
    pending = check.pending() if check is not None else None
    probed = probe_torques(world, *pending) if pending is not None else None
    if world._disabled_actions:  # CausalWorld's own switch: no action reaches the robot
        raise RuntimeError("this world's actions are disabled; a hooked step would apply one")
    sent = step_robot(world, np.asarray(action, np.float64), hook)
    world._disabled_actions = True
    try:
        out = env.step(action)
    finally:
        world._disabled_actions = False
    if probed is not None:
        check.record(sent, probed)
    return out, sent


def probe_torques(world: Any, action: np.ndarray, hook: TorqueHook | None) -> np.ndarray:
    """The torques (S, 9) pybullet would receive on every sub-step for ``action`` and ``hook``
    from the world's present state: every physics client's state saved and restored before
    the probe, the step run, then the state restored again with the robot's own bookkeeping
    (its last state, action and control index).

    pybullet's ``restoreState`` brings back every position and velocity but not all of the
    contact solver's warm start once two or more sub-steps have run, so a checked episode is a
    CausalWorld episode of its own, not the unchecked one bit for bit, and the probe starts
    from a restored state as the step after it does. The same action probed beside itself
    gives the same torque on every first sub-step, and on the later ones differs by more than
    1% of the cap on 0.08% of picking's joint-sub-steps (mean 3e-5 of the cap; none on
    pushing): the check's floor (tested below 0.5%)."""
    # pybullet: imported where used, not at start-up
    import pybullet

    robot = world._robot
    clients = [
        c
        for c in (robot._pybullet_client_full_id, robot._pybullet_client_w_o_goal_id)
        if c is not None
    ]
    saved = [(c, pybullet.saveState(physicsClientId=c)) for c in clients]
    kept = {name: getattr(robot, name, None) for name in _BOOKKEEPING}
    try:
        for c, state in saved:
            pybullet.restoreState(stateId=state, physicsClientId=c)
        return step_robot(world, np.asarray(action, np.float64), hook)
    finally:
        for c, state in saved:
            pybullet.restoreState(stateId=state, physicsClientId=c)
            pybullet.removeState(state, physicsClientId=c)
        for name, value in kept.items():
            setattr(robot, name, value)


#: The robot's own bookkeeping of a step, restored after a probe.
_BOOKKEEPING = (
    "_latest_full_state",
    "_control_index",
    "_last_action",
    "_last_clipped_action",
    "_last_applied_joint_positions",
)
_CONTROLLERS: weakref.WeakKeyDictionary = weakref.WeakKeyDictionary()


def _control_of(world: Any) -> Controller:
    """The controller constants of ``world``, read once per world."""
    control = _CONTROLLERS.get(world)
    if control is None:
        control = _CONTROLLERS[world] = Controller.of(world)
    return control
