"""Rolling an actor out in the environment, collecting arrays."""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import dataclass

import numpy as np

from cfdata.sim.env import CausalWorldEnv
from cfdata.sim.policy import Policy, check_of, hook_of, start_episode


@dataclass
class Rollout:
    """Arrays of one rollout.

    ``observations`` (N+1, D), ``actions`` (N, A), ``rewards`` (N,), ``fractional_success`` (N,).
    """

    observations: np.ndarray
    actions: np.ndarray
    rewards: np.ndarray
    fractional_success: np.ndarray

    def extend(self, other: Rollout) -> Rollout:
        """This rollout continued by ``other``, which started where this one ended.

        ``other.observations[0]`` is dropped: it is our last state (possibly with a mid-episode
        intervention applied, which its event records).
        """
        return Rollout(
            np.concatenate([self.observations, other.observations[1:]]),
            np.concatenate([self.actions, other.actions]),
            np.concatenate([self.rewards, other.rewards]),
            np.concatenate([self.fractional_success, other.fractional_success]),
        )


def rollout(
    env: CausalWorldEnv, actor: Policy, first_obs: np.ndarray, steps: int, start: bool = True
) -> Rollout:
    """Step ``actor`` for ``steps`` steps from ``first_obs`` (stops early at the time limit).

    ``start``: ``first_obs`` starts an episode, so an episodic policy is told (it may probe the
    episode and restart it from the same latched start; see :mod:`cfdata.sim.policy`). The
    actor's sub-step hook and check (:func:`cfdata.sim.policy.hook_of`) act in every step it
    takes, read after each ``act``, and are removed from ``env`` when it returns.
    """
    if start:
        first_obs = start_episode(actor, first_obs, lambda a: env.step(a)[0], env.restart)
    try:
        return _steps(env, actor, first_obs, steps)
    finally:
        env.torque_hook = env.torque_check = None


def _steps(env: CausalWorldEnv, actor: Policy, first_obs: np.ndarray, steps: int) -> Rollout:
    dim = first_obs.shape[0]
    adim = env.action_space.shape[0]
    obs = np.empty((steps + 1, dim), np.float32)
    actions = np.empty((steps, adim), np.float32)
    rewards = np.empty(steps, np.float64)
    fs = np.empty(steps, np.float64)
    obs[0] = first_obs
    n = 0
    for n in range(steps):
        actions[n] = actor.act(obs[n])
        env.torque_hook, env.torque_check = hook_of(actor), check_of(actor)
        o, r, terminated, truncated, info = env.step(actions[n])
        obs[n + 1], rewards[n], fs[n] = o, r, info["fractional_success"]
        if terminated or truncated:
            n += 1
            return Rollout(obs[: n + 1], actions[:n], rewards[:n], fs[:n])
    return Rollout(obs, actions, rewards, fs)


def window(
    step: Callable[[np.ndarray], np.ndarray], actor: Policy, first_obs: np.ndarray, length: int
) -> np.ndarray:
    """``length`` observations (T, D) float32: ``first_obs``, then what ``step(action) -> obs``
    returns for ``actor``'s actions. The one probe loop of the toolkit (a training episode's
    probe, the evaluation twin's, the recording agent's)."""
    out = np.empty((length, len(first_obs)), np.float32)
    out[0] = first_obs
    for t in range(1, length):
        out[t] = step(actor.act(out[t - 1]))
    return out
