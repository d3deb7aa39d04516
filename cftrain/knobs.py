"""Knobs: one-number adjustments of the pretrained actor, and the do-nothing floor.

A knob turns the actor's action ``pi(o)`` (target joint positions, normalised to [-1, 1]) and the
current joint positions ``q`` (normalised the same way) into another action:

- ``gain g``: ``q + g (pi(o) - q)`` on every step: the position controller's effort scaled;
- ``strike g``: the same, on the first :data:`STRIKE_STEPS` steps of the episode only, the
  actor's own action after (a push's first contact: the speed given to the block, which then
  slides about v^2 / (2 mu g));
- ``scale s``: ``s pi(o)``: the joint targets scaled about the middle of their ranges.

Value 1 of every knob is the pretrained actor itself. :class:`HoldStill` commands the current
joint positions: the score of doing nothing (the floor every table carries).
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from cfdata.format.layout import LAYOUT
from cfdata.sim.policy import Policy

_Q = LAYOUT.slice("robot.joint_positions")
#: Steps of a pushing episode that the strike knob acts on (contact comes at steps 4-12, and
#: 60-90% of the block's path is covered by step 30).
STRIKE_STEPS = 30
KINDS = ("gain", "strike", "scale")


@dataclass
class KnobActor:
    """``base`` adjusted by knob ``kind`` at ``value``; ``begin`` restarts its step count."""

    base: Policy
    kind: str
    value: float
    t: int = 0

    def __post_init__(self) -> None:
        if self.kind not in KINDS:
            raise ValueError(f"unknown knob {self.kind!r}; known: {', '.join(KINDS)}")
        self.name = f"{self.kind}={self.value:g}"

    def begin(self, obs: np.ndarray, info: dict) -> None:
        self.t = 0

    def act(self, obs: np.ndarray) -> np.ndarray:
        """obs (D,) -> action (9,) float32."""
        a = self.base.act(obs)
        self.t += 1
        if self.kind == "scale":
            return np.clip(self.value * a, -1.0, 1.0).astype(np.float32)
        if self.kind == "strike" and self.t > STRIKE_STEPS:
            return a
        q = obs[_Q]
        return np.clip(q + self.value * (a - q), -1.0, 1.0).astype(np.float32)


class HoldStill:
    """Commands the current joint positions: the do-nothing floor."""

    name = "hold"

    def act(self, obs: np.ndarray) -> np.ndarray:
        return np.asarray(obs[_Q], np.float32)
