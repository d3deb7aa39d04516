"""The training environment of each variant and representation mode."""

from __future__ import annotations

from pathlib import Path

import gymnasium as gym
import numpy as np

from cfdata.data.interventions import Space
from cfdata.sim.actors import PretrainedActor
from cfdata.sim.env import CausalWorldEnv
from cftrain.common.config import TrainConfig
from cftrain.common.replayable import Replayable
from cftrain.common.sb3 import Monitor
from cftrain.common.wrappers import LatchedConfounders, NewGoalEveryReset, ResidualAction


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
    when ``append``; ``pool``: the arm's pool (the shuffled control's).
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
        env = ResidualAction(env, PretrainedActor(cfg.task), cfg.residual_alpha, cfg.residual_form)
    if monitor is not None:
        env = Monitor(
            env,
            filename=str(monitor),
            info_keywords=("fractional_success",),
            override_existing=not append,
        )
    return Replayable(env), rep_wrapper


def _with_representation(env: gym.Env, cfg: TrainConfig, rep, pool):
    wrapper = cfg.arm.wrap(env, cfg, rep, pool)
    return (env, None) if wrapper is None else (wrapper, wrapper)


__all__ = ["make_env"]
