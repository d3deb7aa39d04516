"""Helpers shared by the benchmarks: timing and a bare loop over CausalWorld."""

from __future__ import annotations

import time
from collections.abc import Callable
from pathlib import Path

import numpy as np

from cfdata.data.interventions import Target
from cfdata.recording.config import RecordConfig
from cfdata.sim.env import CausalWorldEnv
from cfdata.sim.policy import Policy


def best_of(fn: Callable[[], object], repeats: int = 3) -> float:
    """Fastest wall time of ``repeats`` calls (the least disturbed by the shared machine)."""
    times = []
    for _ in range(repeats):
        t = time.perf_counter()
        fn()
        times.append(time.perf_counter() - t)
    return min(times)


def interleaved_best_of(*fns: Callable[[], object], repeats: int = 5) -> list[float]:
    """The fastest wall time of each of ``fns`` over ``repeats`` rounds, each round running
    every one of them in turn (so that a slow spell of the shared machine hits every side)."""
    times: list[list[float]] = [[] for _ in fns]
    for _ in range(repeats):
        for fn, spent in zip(fns, times, strict=True):
            t = time.perf_counter()
            fn()
            spent.append(time.perf_counter() - t)
    return [min(spent) for spent in times]


def interleaved_best_rate(*fns: Callable[[], float], rounds: int) -> list[float]:
    """The highest rate each of ``fns`` returns over ``rounds`` rounds, each round calling every
    one in turn (for functions that time their own hot loop, leaving out their set-up)."""
    best = [0.0] * len(fns)
    for _ in range(rounds):
        best = [max(b, fn()) for b, fn in zip(best, fns, strict=True)]
    return best


def bare_episode(env: CausalWorldEnv, actor: Policy, steps: int, interventions=()) -> None:
    obs, _ = env.reset(options={"interventions": list(interventions)})
    for _ in range(steps):
        obs, *_ = env.step(actor.act(obs))


#: A plain episode's steps (CausalWorld's pushing time limit).
PLAIN_STEPS = 834


def plain_config(episodes: int, out: Path, task: str = "pushing") -> RecordConfig:
    """The plain recording the overhead benchmarks time: ``episodes`` episodes of ``task``, a
    goal drawn at each reset (each goal of the task's), no confounders."""
    # The goal is named although it is plain mode's default: the timed work stays what
    # :func:`bare_plain` does (a goal latched at every reset, on both sides) whatever the default.
    return RecordConfig(
        task=task,
        mode="plain",
        count=episodes,
        out=out,
        confounders=(),
        intervene=Target.GOAL_POSE,
    )


def draws(env: CausalWorldEnv, targets: tuple[Target, ...]) -> list:
    """A draw of each target for every object it names in ``env``'s task (as the recorder
    draws confounders and factual starts), targets the task has no object for left out."""
    return [
        env.sample(t, obj=o) for t in targets if env.spec_.has_object_for(t) for o in env.objects(t)
    ]


def bare_plain(
    env: CausalWorldEnv | None, actor: Policy, episodes: int, task: str = "pushing"
) -> None:
    """The same episodes as :func:`plain_config`'s, stepped with nothing kept; ``env=None``
    builds (and closes) the environment of ``task``, as ``record`` does."""
    world = CausalWorldEnv(task, seed=0) if env is None else env
    try:
        for _ in range(episodes):
            world = seeded(world)
            bare_episode(world, actor, PLAIN_STEPS, draws(world, (Target.GOAL_POSE,)))
    finally:
        if env is None:
            world.close()


def bare_triplet(env: CausalWorldEnv, actor: Policy, horizon: int) -> None:
    """The same simulator work as one default counterfactual triplet, with nothing kept: each
    block's mass and the floor friction latched with a goal (each of the task's goals), then
    C with a new goal."""
    start = draws(env, (Target.BLOCK_MASS, Target.FLOOR_FRICTION, Target.GOAL_POSE))
    bare_episode(env, actor, horizon - 1, start)
    snap = env.snapshot_start()
    obs = env.latch(env.sample(Target.GOAL_POSE, obj=env.objects(Target.GOAL_POSE)[0]))
    for _ in range(horizon - 1):
        obs, *_ = env.step(actor.act(obs))
    env.restore_start(snap)


def stepping_floor(env: CausalWorldEnv, recording) -> None:
    """Step ``env`` with every recorded episode's actions, nothing else: the simulator's own
    cost of a recording (the resets between episodes are not timed)."""
    total = 0.0
    for ep in recording.episodes():
        env.reset()
        t = time.perf_counter()
        for a in ep.actions:
            env.step(a)
        total += time.perf_counter() - t
    return total


#: The parts of a recording that ``profile`` times: name -> (class, method).
PARTS = {
    "stepping": ("cfdata.sim.env:CausalWorldEnv", "step"),
    "latching": ("cfdata.sim.env:CausalWorldEnv", "_latch_all"),
    "latching_c": ("cfdata.sim.env:CausalWorldEnv", "latch"),
    "default_reset": ("causal_world.envs.causalworld:CausalWorld", "reset_default_state"),
    "actor": ("cfdata.sim.actors:PretrainedActor", "act"),
    "state_reads": ("cfdata.sim.env:CausalWorldEnv", "state_variables"),
    "writer": ("cfdata.format.writer:RecordingWriter", "write_episode"),
}


def profile(fn: Callable[[], object]) -> dict[str, float]:
    """Seconds spent in each of ``PARTS`` during ``fn()`` (outermost calls only, so a part
    called inside another is counted once, in the outer one), plus ``total`` and ``other``."""
    import importlib

    spent = dict.fromkeys(PARTS, 0.0)
    depth = [0]
    saved = []
    for name, (where, method) in PARTS.items():
        module, cls = where.split(":")
        owner = getattr(importlib.import_module(module), cls)
        original = getattr(owner, method)
        saved.append((owner, method, original))

        def timed(*a, _orig=original, _name=name, **kw):
            if depth[0]:
                return _orig(*a, **kw)
            depth[0] += 1
            t = time.perf_counter()
            try:
                return _orig(*a, **kw)
            finally:
                spent[_name] += time.perf_counter() - t
                depth[0] -= 1

        setattr(owner, method, timed)
    try:
        t = time.perf_counter()
        fn()
        spent["total"] = time.perf_counter() - t
    finally:
        for owner, method, original in saved:
            setattr(owner, method, original)
    spent["other"] = spent["total"] - sum(spent[k] for k in PARTS)
    return spent


def seeded(env: CausalWorldEnv, seed: int = 0) -> CausalWorldEnv:
    env.rng = np.random.default_rng(seed)
    return env
