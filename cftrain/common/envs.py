"""The training environment of each variant and representation mode."""

from __future__ import annotations

from pathlib import Path

import gymnasium as gym
import numpy as np

from cfdata.data.interventions import Space
from cfdata.sim.actors import PretrainedActor
from cfdata.sim.env import CausalWorldEnv
from cftrain.common import episode_reps
from cftrain.common.config import RepMode, TrainConfig
from cftrain.common.replayable import Replayable
from cftrain.common.sb3 import Monitor
from cftrain.common.wrappers import (
    AppendRepresentation,
    EpisodeRepresentation,
    LatchedConfounders,
    NewGoalEveryReset,
    RepresentationObservation,
    ResidualAction,
)


def episode_rep(
    cfg: TrainConfig, rep=None, seed: int = 0, pool: np.ndarray | None = None
) -> episode_reps.EpisodeRep | None:
    """The :mod:`cftrain.common.episode_reps` object of ``cfg.rep_mode`` (None for ``none``, and for
    the modes handled by their own wrappers: ``constant``, ``probe-privileged``). ``shuffled``
    needs its run's ``pool`` (:mod:`cftrain.common.shuffle_pool`)."""
    if cfg.rep_mode is RepMode.ORACLE:
        return episode_reps.OracleRep(cfg.confounder_range)
    if cfg.rep_mode is RepMode.SHUFFLED:
        if pool is None:
            raise ValueError("the shuffled mode needs its run's shuffle pool")
        return episode_reps.ShuffledRep(pool, rep.horizon, seed)
    if cfg.rep_mode is RepMode.ONLINE:
        return episode_reps.OnlineRep(rep.infer, rep.horizon, rep.dim)
    return None


def make_env(
    cfg: TrainConfig,
    rep=None,
    monitor: Path | None = None,
    append: bool = False,
    pool: np.ndarray | None = None,
):
    """CausalWorld ``cfg.task`` -> time limit -> goal curriculum (all variants but no-intervene)
    -> confounders latched per episode (with ``--confounder-range``) -> representation ->
    residual action (``--residual``) -> Monitor (so that probing steps are not counted) ->
    :class:`cftrain.common.replayable.Replayable` (what an exact resume replays). Returns the env
    and the representation wrapper (or None).

    ``rep``: a :class:`cfmodels.CausalRepresentation`; ``monitor``: the CSV file, appended to
    when ``append``; ``pool``: the shuffled mode's pool.
    """
    env: gym.Env = CausalWorldEnv(
        cfg.task, space=Space.A, seed=cfg.seed, ranges=cfg.confounder_range
    )
    if cfg.episode_steps < env.max_episode_steps:
        env = gym.wrappers.TimeLimit(env, cfg.episode_steps)
    if cfg.variant.new_goal_every_reset:
        env = NewGoalEveryReset(env, Space.A)
    if cfg.confounder_range:
        env = LatchedConfounders(env, cfg.confounder_range, cfg.excluded)
    env, rep_wrapper = _with_representation(env, cfg, rep, pool)
    if cfg.residual:
        env = ResidualAction(env, PretrainedActor(cfg.task), cfg.residual_alpha)
    if monitor is not None:
        env = Monitor(
            env,
            filename=str(monitor),
            info_keywords=("fractional_success",),
            override_existing=not append,
        )
    return Replayable(env), rep_wrapper


def _with_representation(env: gym.Env, cfg: TrainConfig, rep, pool):
    if cfg.rep_mode is RepMode.NONE:
        return env, None
    if cfg.rep_mode is RepMode.CONSTANT:
        wrapper = RepresentationObservation(env, rep.constant)
    elif cfg.rep_mode is RepMode.PROBE_PRIVILEGED:
        probe = PretrainedActor(cfg.task)
        wrapper = EpisodeRepresentation(env, rep.infer, rep.horizon, probe, rep.constant)
    else:
        wrapper = AppendRepresentation(env, episode_rep(cfg, rep, cfg.seed, pool))
    return wrapper, wrapper


__all__ = ["episode_rep", "make_env"]
