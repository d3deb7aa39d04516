"""Adjustments of the pretrained actor where the motors are: torque hooks asked at every
simulation sub-step (:mod:`cfdata.sim.control`), for the knobs and the residual agent.

Each hook turns the sub-step's controller torque ``pd`` (CausalWorld's ``kp (target - q) -
kv qdot`` for the actor's target, from the state the sub-step starts in) into the torque asked of
the motors; CausalWorld's safety check (clip to the cap, damping, clip) follows as always. With
``clip(pd)`` the controller's own clipped torque:

- :class:`ResidualTorque`: ``clip(pd) + alpha r cap``, r in [-1, 1]^9 set once a step;
- :class:`EffortCap`: ``clip(pd, +-e cap)``;
- :class:`FingertipForce`: ``clip(pd) + sum_i J_i(q)^T F_i``, a force ``F_i`` (N) at each
  fingertip from a rule of the sub-step's own state (the squeeze: ``s`` newtons towards the
  block's centre for the tips within reach; the lift cap: the tips' rise held back while the
  block is lifted), ``J_i`` the tip's Jacobian at the sub-step's joint positions.

No margin, no error limit and no dead zone: at its neutral value (r = 0, e = 1, F = 0) each hook
asks ``clip(pd)``, which the safety check's own clip leaves as it is, so the episode is the
actor's bit for bit (tested observation for observation). A hook is ``active`` for the steps its
policy says (a strike's first steps, the approach until contact); inactive it asks ``pd``.
"""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import dataclass, field

import numpy as np

from cfdata.sim.control import SubStep

#: ``rule(sub) -> (3, 3)``: the force (N) at each fingertip on sub-step ``sub``.
ForceRule = Callable[[SubStep], np.ndarray]


@dataclass
class ResidualTorque:
    """``clip(pd) + alpha r cap`` on every sub-step; ``r`` (9,) in [-1, 1] is set once a step by
    the policy that owns the hook."""

    alpha: float
    r: np.ndarray = field(default_factory=lambda: np.zeros(9))
    active: bool = True

    def torque(self, sub: SubStep) -> np.ndarray:
        if not self.active:
            return sub.pd
        return sub.clipped + self.alpha * np.asarray(self.r, np.float64) * sub.control.cap


@dataclass
class EffortCap:
    """``clip(pd, +-e cap)`` on every sub-step: at most ``e`` of the cap, whatever the joint's
    speed (``e`` in (0, 1])."""

    e: float
    active: bool = True

    def torque(self, sub: SubStep) -> np.ndarray:
        if not self.active:
            return sub.pd
        cap = self.e * sub.control.cap
        return np.clip(sub.pd, -cap, cap)


@dataclass
class FingertipForce:
    """``clip(pd) + sum_i J_i(q)^T F_i`` on every sub-step, ``F = rule(sub)`` (3, 3) N; ``acted``
    says whether any sub-step of the last step applied a non-zero force."""

    rule: ForceRule
    active: bool = True
    acted: bool = False

    def torque(self, sub: SubStep) -> np.ndarray:
        if not self.active:
            return sub.pd
        force = np.asarray(self.rule(sub), np.float64)
        if not force.any():
            return sub.clipped
        self.acted = True
        return sub.clipped + np.einsum("fkj,fk->j", sub.view.jacobians(sub.q), force)


def towards_block(newtons: float, reach: float, block: str = "tool_block") -> ForceRule:
    """The squeeze's rule: ``newtons`` at each fingertip within ``reach`` (m) of the block's
    centre, pointing at it; nothing for the tips out of reach."""

    def rule(sub: SubStep) -> np.ndarray:
        tips = sub.view.tips()  # (3, 3) m
        to_block = sub.view.object_position(block) - tips
        dist = np.linalg.norm(to_block, axis=1)
        near = (dist < reach)[:, None]
        return newtons * to_block / np.maximum(dist, 1e-9)[:, None] * near

    return rule


@dataclass
class RiseCap:
    """The lift cap's rule: while the block is ``lifted`` (m) above ``start`` (its height at the
    episode's first sub-step), each fingertip rising faster than ``free`` (m/s) is held back
    with ``k`` newtons per m/s of the excess (``J_i qdot``, the tip's velocity)."""

    k: float
    lifted: float
    free: float
    block: str = "tool_block"
    start: float | None = None

    def __call__(self, sub: SubStep) -> np.ndarray:
        force = np.zeros((3, 3))
        height = float(sub.view.object_position(self.block)[2])
        if self.start is None:
            self.start = height
        if height - self.start < self.lifted:
            return force
        rise = sub.view.jacobians(sub.q)[:, 2, :] @ sub.qdot  # (3,) m/s
        force[:, 2] = -self.k * np.maximum(rise - self.free, 0.0)
        return force
