"""Seeded episodes of a confounder protocol, shared by the paired evaluations, the analyses and
the training run's periodic scores: the world (a goal from space A and the protocol's
confounders, latched per episode), each episode's seed from ``(seed, protocol, k)`` alone, and
one episode rolled out."""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from cfdata.data.interventions import Space
from cfdata.recording.config import EPISODE_STEPS
from cfdata.recording.seeds import item_seed
from cfdata.sim.env import CausalWorldEnv
from cfdata.sim.policy import Policy
from cfdata.sim.rollout import rollout
from cftrain.common.wrappers import LatchedConfounders, NewGoalEveryReset


@dataclass
class EpisodeWorld:
    """The world of a protocol (anything with ``ranges`` and ``excluded``): a goal from space A
    and the protocol's confounders per episode, seeded per episode."""

    protocol: object
    task: str = "pushing"

    def __post_init__(self) -> None:
        base = CausalWorldEnv(self.task, space=Space.A, seed=0, ranges=self.protocol.ranges)
        self.env = LatchedConfounders(
            NewGoalEveryReset(base, Space.A), self.protocol.ranges, self.protocol.excluded
        )

    def reset(self, seed: int):
        return self.env.reset(seed=seed)

    def close(self) -> None:
        self.env.close()


def episode_seeds(seed: int, protocol_index: int, episodes: int) -> list[int]:
    return [item_seed(seed, k, protocol_index, 7) for k in range(episodes)]


def run_episode(world: EpisodeWorld, agent: Policy, seed: int, steps: int = EPISODE_STEPS) -> dict:
    """One seeded episode; the agent is told where it starts (``begin``, with the true values
    for an oracle; ``start_episode`` for a privileged probe)."""
    obs, info = world.reset(seed)
    probe = getattr(agent, "episodes", None) is not None
    if not probe and hasattr(agent, "begin"):
        agent.begin(obs, info)
    r = rollout(world.env.unwrapped, agent, obs, steps, start=probe)
    return {
        "seed": seed,
        "confounders": {k: v[0] for k, v in info["confounders"].items()},
        "full_integrated": float(np.mean(r.fractional_success)),
        "last": float(r.fractional_success[-1]),
    }
