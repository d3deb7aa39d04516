"""Knobs: one-number adjustments of the pretrained actor, and the do-nothing floor.

A knob turns the actor's action ``pi(o)`` (target joint positions, normalised to [-1, 1]) and the
current joint positions ``q`` (normalised the same way) into another action:

- ``gain g``: ``q + g (pi(o) - q)`` on every step: the joint targets moved nearer (g < 1) or
  farther (g > 1);
- ``strike g``: the same, on the first :data:`STRIKE_STEPS` steps of the episode only, the
  actor's own action after;
- ``scale s``: ``s pi(o)``: the joint targets scaled about the middle of their ranges;
- ``effort e``: the joint error capped so that the controller's torque is at most ``e`` times
  its cap: ``q + kv qdot / kp + clip(target - q - kv qdot / kp, +-e delta_sat)`` in radians,
  ``delta_sat = cap / kp`` the error at which the proportional torque saturates (at rest this is
  ``q + clip(target - q, +-e delta_sat)``; the velocity term keeps the cap at ``e`` times the
  torque whatever the joint's speed). The gains and the cap are CausalWorld's own
  (:class:`cftrain.common.manipulation.Controller`);
- ``effort_strike e``: the effort cap on the first :data:`STRIKE_STEPS` steps only;
- ``approach e``: the effort cap until the first contact (the block has moved
  :data:`CONTACT_M` from where it stood at the episode's first step), the actor's own action
  after: the speed the fingers reach the block with;
- ``delay d``: the robot held still (:class:`HoldStill`) for the first ``d`` steps, the actor
  after: a timing offset (the episode's horizon stays the same);
- ``squeeze s``: while a fingertip is within :data:`SQUEEZE_REACH` of the block's centre
  (the actor's own action otherwise), each tip in reach pushes
  towards it with ``s`` newtons on top of what the actor asks: ``J_i^T (s n_i)`` added to the
  torque (``J_i`` the tip's Jacobian, :mod:`cftrain.common.kinematics`; ``n_i`` the unit vector
  from the tip to the block's centre, both from the observation), the actor's joint error held
  to one saturation error (:data:`SQUEEZE_MARGIN`) so that the extra torque is not lost behind
  a far target (:meth:`cftrain.common.manipulation.Controller.capped`). Where the actor
  saturates a joint, only the part of the force against its torque reaches the motor. It needs
  the episode's robot (:meth:`KnobActor.attach`);
- ``lift k``: a lift-rate cap. While the block is lifted (:data:`LIFTED_M` above where it stood
  at the episode's first step), each fingertip rising faster than :data:`LIFT_FREE` is held back
  with ``k`` newtons per m/s of the excess (``J_i^T F_i``, ``F_i = -k (v_i - LIFT_FREE) z``, the
  tip's speed ``v_i = J_i qdot``), through the same margin as the squeeze; the actor's own
  action otherwise. It needs the episode's robot.

The pretrained actor commands targets at the edge of their range (most of its action components
are at +-1, joint errors of 1.5-2 rad against a saturation error of 0.036 rad), so ``gain``,
``strike`` and ``scale`` mostly move targets that stay far away and leave the applied torque as
it was (:mod:`cftrain.common.manipulation` measures it); ``effort`` acts below the clip.

Value 1 of every knob but ``delay``, ``squeeze`` and ``lift`` is the pretrained actor itself
(for ``effort``: the cap at the full torque equals the actor's torque on each step's first
sub-step, and is not applied); ``delay 0``, ``squeeze 0`` and ``lift 0`` are the actor
(:func:`identity`).
:class:`HoldStill` commands the current joint positions: the score of doing nothing (the floor
every table carries).
"""

from __future__ import annotations

from dataclasses import dataclass, field
from functools import lru_cache

import numpy as np

from cfdata.data.layout import LAYOUT
from cfdata.sim.policy import Policy
from cftrain.common.kinematics import Kinematics
from cftrain.common.manipulation import controller

_Q = LAYOUT.slice("robot.joint_positions")
_BLOCK = LAYOUT.slice("tool_block.cartesian_position")
_TIPS = LAYOUT.slice("robot.end_effector_positions")
#: Steps of an episode that the strike knobs act on (a pushing actor reaches the block at steps
#: 4-12).
STRIKE_STEPS = 30
#: The ``approach`` knob's contact: the block has moved this far (m) from its first position.
CONTACT_M = 0.002
#: The ``squeeze`` knob pushes with the fingertips within this distance (m) of the block's centre.
SQUEEZE_REACH = 0.08
#: The ``squeeze`` knob holds the actor's joint error to this many saturation errors: one, so
#: that a force of a fraction of the cap against a saturated joint lowers its torque at once.
SQUEEZE_MARGIN = 1.0
#: The ``lift`` knob acts while the block is this far (m) above its first height.
LIFTED_M = 0.01
#: The ``lift`` knob lets the fingertips rise this fast (m/s) before it holds them back.
LIFT_FREE = 0.05
KINDS = (
    *("gain", "strike", "scale", "effort", "effort_strike"),
    *("approach", "delay", "squeeze", "lift"),
)
#: Knobs that cap the effort (their value a share of the torque, in (0, 1]).
EFFORT = ("effort", "effort_strike", "approach")
#: Knobs that act through the controller's constants.
CONTROLLED = (*EFFORT, "squeeze", "lift")
#: Knobs that need the episode's robot (its Jacobians).
KINEMATIC = ("squeeze", "lift")
#: Knobs whose value 0, not 1, is the actor.
ZERO_IS_ACTOR = ("delay", "squeeze", "lift")


def identity(kind: str) -> float:
    """The value at which knob ``kind`` is the pretrained actor itself (0 for ``delay``,
    ``squeeze`` and ``lift``, else 1)."""
    return 0.0 if kind in ZERO_IS_ACTOR else 1.0


def is_actor(kind: str, value: float) -> bool:
    """Whether ``kind`` at ``value`` is the unadjusted actor."""
    return value == identity(kind)


@lru_cache(maxsize=1)
def block_bounds() -> tuple[np.ndarray, np.ndarray]:
    """(3,) low and high of CausalWorld's bounds for ``tool_block_cartesian_position`` (m),
    read from a stage built once per process."""
    # gymnasium: imported where used, not at start-up
    from cfdata.sim.env import CausalWorldEnv

    env = CausalWorldEnv("pushing", seed=0)
    try:
        bounds = env._cw._stage._stage_observations
        key = "tool_block_cartesian_position"
        low = np.asarray(bounds._lower_bounds[key], np.float64)
        return low, np.asarray(bounds._upper_bounds[key], np.float64)
    finally:
        env.close()


def block_scale() -> np.ndarray:
    """(3,) metres per normalised unit of the block's position."""
    low, high = block_bounds()
    return (high - low) / 2.0


def block_position(obs: np.ndarray) -> np.ndarray:
    """(3,) the block's centre in metres from an observation (D,)."""
    low, _ = block_bounds()
    return low + (np.asarray(obs[_BLOCK], np.float64) + 1.0) * block_scale()


def effort_capped(action: np.ndarray, obs: np.ndarray, e: float, control) -> np.ndarray:
    """``action`` (9,) with its joint error capped to ``e`` times the saturation error, the
    velocity feedback allowed for (see the module's docstring); normalised, float32."""
    return control.capped(action, obs, e)


@dataclass
class KnobActor:
    """``base`` adjusted by knob ``kind`` at ``value``; ``begin`` restarts its step count. The
    effort knobs use ``control`` (default: CausalWorld's, read once per process)."""

    base: Policy
    kind: str
    value: float
    t: int = 0
    control: object = field(default=None, repr=False)
    start: np.ndarray | None = field(default=None, repr=False)  # the block's first position
    touched: bool = False  # approach: the block has moved (the knob acts no more)
    kinematics: Kinematics | None = field(default=None, repr=False)  # squeeze, lift: the robot's
    near: bool = False  # squeeze, lift: the knob added a force on the last step

    def __post_init__(self) -> None:
        if self.kind not in KINDS:
            raise ValueError(f"unknown knob {self.kind!r}; known: {', '.join(KINDS)}")
        if self.kind in EFFORT and not 0 < self.value <= 1:
            raise ValueError(f"an effort cap is in (0, 1], got {self.value}")
        if self.kind == "delay" and (self.value < 0 or self.value != int(self.value)):
            raise ValueError(f"a delay is a whole number of steps >= 0, got {self.value}")
        if self.kind in KINEMATIC and self.value < 0:
            raise ValueError(f"{self.kind} is >= 0 (N, or N per m/s), got {self.value}")
        if self.kind in CONTROLLED and self.control is None:
            self.control = controller()
        self.name = f"{self.kind}={self.value:g}"

    @property
    def acting(self) -> bool:
        """Whether the knob acted on the last step (a strike on its first steps only, a delay on
        its held steps, the approach cap until contact)."""
        if self.kind.endswith("strike"):
            return self.t <= STRIKE_STEPS
        if self.kind == "delay":
            return self.t <= self.value
        if self.kind == "approach":
            return not self.touched
        if self.kind in KINEMATIC:
            return self.near
        return True

    @property
    def needs_robot(self) -> bool:
        """Whether the knob needs the episode's robot (:meth:`attach`) to act."""
        return self.kind in KINEMATIC and not is_actor(self.kind, self.value)

    def attach(self, robot) -> None:
        """The episode's CausalWorld robot (``env._cw._robot``), whose Jacobians ``squeeze``
        and ``lift`` use; other knobs need none."""
        if self.kind in KINEMATIC:
            self.kinematics = Kinematics.of(robot)

    def begin(self, obs: np.ndarray, info: dict) -> None:
        self.t = 0
        self.start = None
        self.touched = False
        self.near = False

    def act(self, obs: np.ndarray) -> np.ndarray:
        """obs (D,) -> action (9,) float32."""
        a = self.base.act(obs)
        self.t += 1
        if self.kind == "scale":
            return np.clip(self.value * a, -1.0, 1.0).astype(np.float32)
        if self.kind.endswith("strike") and self.t > STRIKE_STEPS:
            return a
        if self.kind == "delay":
            return HoldStill().act(obs) if self.t <= self.value else a
        if self.kind == "approach" and self._contact(obs):
            return a
        if self.kind == "squeeze":
            return a if self.value == 0.0 else self._squeeze(a, obs)
        if self.kind == "lift":
            return a if self.value == 0.0 else self._lift(a, obs)
        if self.kind in EFFORT:
            return a if self.value == 1.0 else effort_capped(a, obs, self.value, self.control)
        q = obs[_Q]
        return np.clip(q + self.value * (a - q), -1.0, 1.0).astype(np.float32)

    def _squeeze(self, a: np.ndarray, obs: np.ndarray) -> np.ndarray:
        """The actor's action with ``J_i^T (s n_i)`` added to its torque for the tips in reach."""
        if self.kinematics is None:
            raise RuntimeError("squeeze needs the episode's robot: KnobActor.attach(robot)")
        c = self.control
        tips = self.kinematics.tips(obs[_TIPS])  # (3, 3)
        to_block = block_position(obs) - tips
        dist = np.linalg.norm(to_block, axis=1)
        reach = dist < SQUEEZE_REACH
        self.near = bool(reach.any())
        if not self.near:  # nothing to add: the actor's own action, not capped
            return a
        force = self.value * to_block / np.maximum(dist, 1e-9)[:, None] * reach[:, None]
        q, _ = c.state(obs)
        tau = np.einsum("fkj,fk->j", self.kinematics.jacobians(q), force)  # (9,)
        return c.capped(a, obs, SQUEEZE_MARGIN, tau / c.cap)

    def _lift(self, a: np.ndarray, obs: np.ndarray) -> np.ndarray:
        """The actor's action with the tips' rise above :data:`LIFT_FREE` held back, while the
        block is lifted."""
        if self.kinematics is None:
            raise RuntimeError("lift needs the episode's robot: KnobActor.attach(robot)")
        c = self.control
        height = block_position(obs)[2]
        if self.start is None:
            self.start = np.array([height])
        self.near = False
        if height - self.start[0] < LIFTED_M:
            return a
        q, qdot = c.state(obs)
        jac = self.kinematics.jacobians(q)  # (3, 3, 9)
        excess = np.maximum(jac[:, 2, :] @ qdot - LIFT_FREE, 0.0)  # (3,) m/s upward
        if not excess.any():
            return a
        self.near = True
        force = np.zeros((3, 3))
        force[:, 2] = -self.value * excess
        tau = np.einsum("fkj,fk->j", jac, force)  # (9,)
        return c.capped(a, obs, SQUEEZE_MARGIN, tau / c.cap)

    def _contact(self, obs: np.ndarray) -> bool:
        """Whether the block has moved :data:`CONTACT_M` from its first position (latched)."""
        if not self.touched:
            pos = np.asarray(obs[_BLOCK], np.float64) * block_scale()
            if self.start is None:
                self.start = pos
            self.touched = bool(np.linalg.norm(pos - self.start) > CONTACT_M)
        return self.touched


class HoldStill:
    """Commands the current joint positions: the do-nothing floor."""

    name = "hold"

    def act(self, obs: np.ndarray) -> np.ndarray:
        return np.asarray(obs[_Q], np.float32)
