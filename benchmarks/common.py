"""Helpers shared by the benchmarks: timing and a bare loop over CausalWorld."""

from __future__ import annotations

import time
from collections.abc import Callable

import numpy as np

from cfdata.actors import Actor
from cfdata.env import CausalWorldEnv
from cfdata.interventions import Target


def best_of(fn: Callable[[], object], repeats: int = 3) -> float:
    """Fastest wall time of ``repeats`` calls (the least disturbed by the shared machine)."""
    times = []
    for _ in range(repeats):
        t = time.perf_counter()
        fn()
        times.append(time.perf_counter() - t)
    return min(times)


def bare_episode(env: CausalWorldEnv, actor: Actor, steps: int, interventions=()) -> None:
    obs, _ = env.reset(options={"interventions": list(interventions)})
    for _ in range(steps):
        obs, *_ = env.step(actor.act(obs))


def bare_triplet(env: CausalWorldEnv, actor: Actor, horizon: int) -> None:
    """The same simulator work as one default counterfactual triplet, with nothing kept."""
    conf = [env.sample(Target.BLOCK_MASS), env.sample(Target.FLOOR_FRICTION)]
    bare_episode(env, actor, horizon - 1, [*conf, env.sample(Target.GOAL_POSE)])
    snap = env.snapshot_start()
    obs = env.latch(env.sample(Target.GOAL_POSE))
    for _ in range(horizon - 1):
        obs, *_ = env.step(actor.act(obs))
    env.restore_start(snap)


def seeded(env: CausalWorldEnv, seed: int = 0) -> CausalWorldEnv:
    env.rng = np.random.default_rng(seed)
    return env
