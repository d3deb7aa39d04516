"""The shuffled control's pool: online U of episodes from the training distribution, fixed
when a run starts and saved with it (``RUN/shuffle_pool.npy``, float32 (N, R)).

A shuffled agent is shown one of these in every episode, on the online schedule, in training and
in evaluation alike, so "another episode's U" never comes from the protocol being scored (in a
narrow protocol such a U would encode nearly the same confounders as the episode's own).

Episode k of the pool: the training world (goal from space A, confounders drawn from the run's
ranges minus its held-out corner), seeded from ``(run seed, k)``; its first T observations under
the pretrained actor (what a residual agent does before it learns), encoded by the CF model.
"""

from __future__ import annotations

import io
from pathlib import Path
from typing import TYPE_CHECKING

import numpy as np

from cfdata.base.arrays import load_npy
from cfdata.base.atomic import write_bytes
from cfdata.base.errors import ConfigError
from cfdata.data.interventions import Space
from cfdata.recording.seeds import item_seed
from cfdata.sim.actors import PretrainedActor

# for type checking only: the config imports the arms and the shuffled arm imports this module,
# so importing the config here would close a circle in the import graph
if TYPE_CHECKING:
    from cftrain.common.config import TrainConfig

FILE = "shuffle_pool.npy"
#: Episodes in a pool.
SIZE = 64


def build(cfg: TrainConfig, rep, size: int = SIZE) -> np.ndarray:
    """(size, R) float32: the online U of ``size`` training-distribution episodes."""
    # gymnasium: imported where used, not at start-up
    from cfdata.sim.env import CausalWorldEnv
    from cfdata.sim.rollout import window
    from cftrain.common.wrappers import LatchedConfounders, NewGoalEveryReset

    env = CausalWorldEnv(cfg.task, space=Space.A, seed=cfg.seed, ranges=cfg.confounder_range)
    world = NewGoalEveryReset(env, Space.A)
    if cfg.confounder_range:
        world = LatchedConfounders(world, cfg.confounder_range, cfg.excluded)
    actor = PretrainedActor(cfg.task)
    out = np.empty((size, rep.dim), np.float32)
    try:
        for k in range(size):
            obs, _ = world.reset(seed=item_seed(cfg.seed, k, 11))
            out[k] = rep.infer(window(lambda a: env.step(a)[0], actor, obs, rep.horizon))
    finally:
        world.close()
    return out


def load(path: Path, width: int) -> np.ndarray:
    """A saved pool, checked: a plain finite float array (N, width), never unpickled."""
    try:
        pool = load_npy(path)
    except (OSError, ValueError) as exc:
        raise ConfigError(f"{path}: not a shuffle pool ({exc})") from None
    if pool.ndim != 2 or pool.shape[1] != width or len(pool) < 1 or pool.dtype.kind != "f":
        raise ConfigError(f"{path}: a shuffle pool is (N, {width}) floats, got {pool.shape}")
    if not np.isfinite(pool).all():
        raise ConfigError(f"{path}: the shuffle pool has non-finite values")
    return pool.astype(np.float32)


def load_or_build(root: Path, cfg: TrainConfig, rep) -> np.ndarray:
    """The pool of the run folder ``root``: read when it is there, else built and saved."""

    path = Path(root) / FILE
    if path.is_file():
        return load(path, rep.dim)
    pool = build(cfg, rep)

    buffer = io.BytesIO()
    np.save(buffer, pool, allow_pickle=False)
    write_bytes(path, buffer.getvalue())
    return pool
