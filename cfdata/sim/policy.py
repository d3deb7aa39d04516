"""The one policy protocol: what acts in a recording, in a training probe and in evaluation.

A policy maps one observation to one action. One that needs to know where an episode starts
(an agent that infers its representation from the episode's first observations) also has
``start_episode``, which the rollout calls on the episode's first observation. One that adjusts
the torque inside the simulator's sub-step loop (a knob, a residual agent) also has ``hook``, a
:class:`cfdata.sim.control.TorqueHook` that every step of the world it acts in asks; one that
checks what another would have sent on the same state (the manipulation check) has ``check``.
"""

from __future__ import annotations

from collections.abc import Callable
from typing import TYPE_CHECKING, Protocol, runtime_checkable

import numpy as np

if TYPE_CHECKING:
    from cfdata.sim.control import TorqueCheck, TorqueHook

#: ``step(action (A,)) -> observation (D,)``: one step of the world a policy acts in.
Step = Callable[[np.ndarray], np.ndarray]


@runtime_checkable
class Policy(Protocol):
    """``act(observation (D,) float32) -> action (A,) float32 in [-1, 1]``."""

    name: str

    def act(self, obs: np.ndarray) -> np.ndarray: ...


@runtime_checkable
class EpisodicPolicy(Policy, Protocol):
    """A policy told where episodes start. ``start_episode(first_obs, step, restart)`` may probe
    the world with ``step``; it then calls ``restart()`` (back to the same start) and returns
    the observation to act on."""

    def start_episode(
        self, first_obs: np.ndarray, step: Step, restart: Callable[[], np.ndarray]
    ) -> np.ndarray: ...


def start_episode(
    policy: Policy, first_obs: np.ndarray, step: Step, restart: Callable[[], np.ndarray]
) -> np.ndarray:
    """The observation ``policy`` acts on first: ``first_obs``, or what its ``start_episode``
    returns when it has one."""
    if isinstance(policy, EpisodicPolicy):
        return policy.start_episode(first_obs, step, restart)
    return first_obs


@runtime_checkable
class AdjustedPolicy(Policy, Protocol):
    """A policy whose adjustment acts at every simulation sub-step: ``hook`` (None: none on this
    episode), read at every step, after ``act``."""

    hook: TorqueHook | None


def hook_of(policy: Policy | None) -> TorqueHook | None:
    """The sub-step hook ``policy`` acts through now (None for a plain policy)."""
    return getattr(policy, "hook", None)


def check_of(policy: Policy | None) -> TorqueCheck | None:
    """The manipulation check ``policy`` carries (None for a plain policy)."""
    return getattr(policy, "check", None)
