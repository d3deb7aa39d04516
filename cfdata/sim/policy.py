"""The one policy protocol: what acts in a recording, in a training probe and in evaluation.

A policy maps one observation to one action. One that needs to know where an episode starts
(an agent that infers its representation from the episode's first observations) also has
``start_episode``, which the rollout calls on the episode's first observation.
"""

from __future__ import annotations

from collections.abc import Callable
from typing import Protocol, runtime_checkable

import numpy as np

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
