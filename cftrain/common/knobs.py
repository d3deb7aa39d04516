"""Knobs: one-number adjustments of the pretrained actor, and the do-nothing floor.

A knob turns the actor's action ``pi(o)`` (target joint positions, normalised to [-1, 1]) and the
current joint positions ``q`` (normalised the same way) into another action, or acts on the
torque at every simulation sub-step through a hook (:mod:`cftrain.common.adjustments`,
:mod:`cfdata.sim.control`):

- ``gain g``: ``q + g (pi(o) - q)`` on every step: the joint targets moved nearer (g < 1) or
  farther (g > 1);
- ``strike g``: the same, on the first :data:`STRIKE_STEPS` steps of the episode only, the
  actor's own action after;
- ``scale s``: ``s pi(o)``: the joint targets scaled about the middle of their ranges;
- ``effort e``: the torque capped at ``e`` times the motors' cap on every sub-step,
  ``clip(pd, +-e cap)`` (:class:`cftrain.common.adjustments.EffortCap`);
- ``effort_strike e``: the effort cap on the first :data:`STRIKE_STEPS` steps only;
- ``approach e``: the effort cap until the first contact (the block has moved
  :data:`CONTACT_M` from where it stood at the episode's first step), the actor's own action
  after: the speed the fingers reach the block with;
- ``delay d``: the robot held still (:class:`HoldStill`) for the first ``d`` steps, the actor
  after: a timing offset (the episode's horizon stays the same);
- ``squeeze s``: a pure fingertip force: on every sub-step, each fingertip within
  :data:`SQUEEZE_REACH` of the block's centre pushes towards it with ``s`` newtons on top of
  the actor's clipped torque, ``J_i^T (s n_i)`` (``J_i`` the tip's Jacobian at the sub-step's
  joint positions, ``n_i`` the unit vector from the tip to the block's centre, both from the
  simulator as the sub-step starts). Where the actor saturates a joint, only the part of the
  force against its torque reaches the motor;
- ``lift k``: a lift-rate cap. While the block is lifted (:data:`LIFTED_M` above where it stood
  at the episode's first sub-step), each fingertip rising faster than :data:`LIFT_FREE` is held
  back with ``k`` newtons per m/s of the excess (``F_i = -k (v_i - LIFT_FREE) z``, the tip's
  speed ``v_i = J_i qdot``), on every sub-step.

The earlier form of the torque knobs (``form="step"``) acted on the joint target once a step,
which CausalWorld holds for the step's 3 sub-steps: the effort cap computed from the first
sub-step's state, the squeeze and the lift cap through a joint error held to one saturation
error (:data:`SQUEEZE_MARGIN`, :meth:`cfdata.sim.control.Controller.capped`); it stays for the
results measured with it and needs the episode's world (:meth:`KnobActor.attach`).

The pretrained actor commands targets at the edge of their range (most of its action components
are at +-1, joint errors of 1.5-2 rad against a saturation error of 0.036 rad), so ``gain``,
``strike`` and ``scale`` mostly move targets that stay far away and leave the applied torque as
it was (:mod:`cftrain.common.manipulation` measures it); the torque knobs act below the clip.

Value 1 of every knob but ``delay``, ``squeeze`` and ``lift`` is the pretrained actor itself;
``delay 0``, ``squeeze 0`` and ``lift 0`` are the actor (:func:`identity`): at that value every
sub-step hook asks the controller's own clipped torque, which is the actor bit for bit (tested).
:class:`HoldStill` commands the current joint positions: the score of doing nothing (the floor
every table carries).
"""

from __future__ import annotations

from dataclasses import dataclass, field
from functools import lru_cache

import numpy as np

from cfdata.data.layout import LAYOUT
from cfdata.sim.control import Controller, TorqueHook, WorldView, controller
from cfdata.sim.policy import Policy
from cftrain.common.adjustments import EffortCap, FingertipForce, RiseCap, towards_block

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
#: The earlier form of ``squeeze`` and ``lift`` held the actor's joint error to this many
#: saturation errors, so that a force against a saturated joint lowered its torque at once.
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
#: Knobs that act on the torque (through a sub-step hook, or the controller's constants in the
#: earlier form).
CONTROLLED = (*EFFORT, "squeeze", "lift")
#: Knobs that push with the fingertips (their Jacobians).
KINEMATIC = ("squeeze", "lift")
#: Knobs whose value 0, not 1, is the actor.
ZERO_IS_ACTOR = ("delay", "squeeze", "lift")
#: ``substep``: the torque knobs act at every simulation sub-step (the default); ``step``: their
#: earlier form, once a step through the joint target.
FORMS = ("substep", "step")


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
        return env.observation_bound("tool_block_cartesian_position")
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
    """The earlier form of the effort cap: ``action`` (9,) with its joint error capped to ``e``
    times the saturation error on the step's first sub-step; normalised, float32."""
    return control.capped(action, obs, e)


@dataclass
class KnobActor:
    """``base`` adjusted by knob ``kind`` at ``value``, in ``form`` (:data:`FORMS`); ``begin``
    restarts its step count. A torque knob's :attr:`hook` acts at every sub-step of the world
    it steps in (the rollout installs it); the earlier form uses ``control`` (default:
    CausalWorld's, read once per process)."""

    base: Policy
    kind: str
    value: float
    form: str = "substep"
    t: int = 0
    control: Controller | None = field(default=None, repr=False)
    start: np.ndarray | None = field(default=None, repr=False)  # the block's first position
    touched: bool = False  # approach: the block has moved (the knob acts no more)
    view: WorldView | None = field(default=None, repr=False)  # the earlier squeeze, lift
    tips_bounds: tuple[np.ndarray, np.ndarray] | None = field(default=None, repr=False)
    near: bool = False  # the earlier squeeze, lift: the knob added a force on the last step

    def __post_init__(self) -> None:
        if self.kind not in KINDS:
            raise ValueError(f"unknown knob {self.kind!r}; known: {', '.join(KINDS)}")
        if self.form not in FORMS:
            raise ValueError(f"unknown knob form {self.form!r}; known: {', '.join(FORMS)}")
        if self.kind in EFFORT and not 0 < self.value <= 1:
            raise ValueError(f"an effort cap is in (0, 1], got {self.value}")
        if self.kind == "delay" and (self.value < 0 or self.value != int(self.value)):
            raise ValueError(f"a delay is a whole number of steps >= 0, got {self.value}")
        if self.kind in KINEMATIC and self.value < 0:
            raise ValueError(f"{self.kind} is >= 0 (N, or N per m/s), got {self.value}")
        if self.kind in CONTROLLED and self.control is None:
            self.control = controller()
        self.hook: TorqueHook | None = self._new_hook()
        suffix = "" if self.form == "substep" else "@step"
        self.name = f"{self.kind}{suffix}={self.value:g}"

    def _new_hook(self) -> TorqueHook | None:
        if self.form != "substep" or self.kind not in CONTROLLED:
            return None
        if self.kind in EFFORT:
            return EffortCap(self.value)
        if self.kind == "squeeze":
            return FingertipForce(towards_block(self.value, SQUEEZE_REACH))
        return FingertipForce(RiseCap(self.value, LIFTED_M, LIFT_FREE))

    @property
    def acting(self) -> bool:
        """Whether the knob acted on the last step (a strike on its first steps only, a delay on
        its held steps, the approach cap until contact, a fingertip force where it pushed)."""
        if self.kind.endswith("strike"):
            return self.t <= STRIKE_STEPS
        if self.kind == "delay":
            return self.t <= self.value
        if self.kind == "approach":
            return not self.touched
        if self.kind in KINEMATIC:
            return self.hook.acted if self.hook is not None else self.near
        return True

    @property
    def needs_robot(self) -> bool:
        """Whether the knob needs the episode's world (:meth:`attach`) to act: the earlier form
        of ``squeeze`` and ``lift`` (the sub-step form reads the world from the sub-step)."""
        return (
            self.form == "step" and self.kind in KINEMATIC and not is_actor(self.kind, self.value)
        )

    def attach(self, env) -> None:
        """The episode's world (a :class:`cfdata.sim.env.CausalWorldEnv`), whose Jacobians the
        earlier ``squeeze`` and ``lift`` use; other knobs need none."""
        if self.kind in KINEMATIC:
            self.view = env.view()
            self.tips_bounds = env.observation_bound("end_effector_positions")

    def begin(self, obs: np.ndarray, info: dict) -> None:
        self.t = 0
        self.start = None
        self.touched = False
        self.near = False
        self.hook = self._new_hook()

    def act(self, obs: np.ndarray) -> np.ndarray:
        """obs (D,) -> action (9,) float32."""
        a = self.base.act(obs)
        self.t += 1
        if self.kind == "scale":
            return np.clip(self.value * a, -1.0, 1.0).astype(np.float32)
        if self.kind == "delay":
            return HoldStill().act(obs) if self.t <= self.value else a
        if self.hook is not None:
            return self._set_hook(a, obs)
        if self.kind.endswith("strike") and self.t > STRIKE_STEPS:
            return a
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

    def _set_hook(self, a: np.ndarray, obs: np.ndarray) -> np.ndarray:
        """The actor's own action, the hook told whether it acts on this step."""
        hook = self.hook
        if self.kind.endswith("strike"):
            hook.active = self.t <= STRIKE_STEPS
        elif self.kind == "approach":
            hook.active = not self._contact(obs)
        if isinstance(hook, FingertipForce):
            hook.acted = False
        return a

    def _tips(self, obs: np.ndarray) -> np.ndarray:
        lo, hi = self.tips_bounds
        return (lo + (np.asarray(obs[_TIPS], np.float64) + 1.0) / 2.0 * (hi - lo)).reshape(3, 3)

    def _squeeze(self, a: np.ndarray, obs: np.ndarray) -> np.ndarray:
        """The earlier squeeze: the actor's action with ``J_i^T (s n_i)`` added to its torque on
        the step's first sub-step, its error held to one saturation error."""
        if self.view is None:
            raise RuntimeError("the step-form squeeze needs the episode's world: attach(env)")
        c = self.control
        to_block = block_position(obs) - self._tips(obs)
        dist = np.linalg.norm(to_block, axis=1)
        reach = dist < SQUEEZE_REACH
        self.near = bool(reach.any())
        if not self.near:  # nothing to add: the actor's own action, not capped
            return a
        force = self.value * to_block / np.maximum(dist, 1e-9)[:, None] * reach[:, None]
        q, _ = c.state(obs)
        tau = np.einsum("fkj,fk->j", self.view.jacobians(q), force)  # (9,)
        return c.capped(a, obs, SQUEEZE_MARGIN, tau / c.cap)

    def _lift(self, a: np.ndarray, obs: np.ndarray) -> np.ndarray:
        """The earlier lift cap: the actor's action with the tips' rise above
        :data:`LIFT_FREE` held back on the step's first sub-step, while the block is lifted."""
        if self.view is None:
            raise RuntimeError("the step-form lift needs the episode's world: attach(env)")
        c = self.control
        height = block_position(obs)[2]
        if self.start is None:
            self.start = np.array([height])
        self.near = False
        if height - self.start[0] < LIFTED_M:
            return a
        q, qdot = c.state(obs)
        jac = self.view.jacobians(q)  # (3, 3, 9)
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
