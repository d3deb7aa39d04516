"""The training environment of each variant."""

from __future__ import annotations

from pathlib import Path

import gymnasium as gym

from cfdata.actors import PretrainedActor
from cfdata.env import CausalWorldEnv
from cfdata.interventions import Space
from cftrain.config import RepMode, TrainConfig
from cftrain.sb3 import Monitor
from cftrain.wrappers import EpisodeRepresentation, NewGoalEveryReset, RepresentationObservation


def make_env(cfg: TrainConfig, rep=None, monitor: Path | None = None, append: bool = False):
    """CausalWorld ``cfg.task`` -> goal curriculum (all variants but no-intervene) ->
    representation (the variants that use one) -> Monitor (outermost, so that probing steps
    are not counted). Returns the env and the representation wrapper (or None).

    ``rep``: a :class:`cfmodels.rep.CausalRepresentation`; ``monitor``: the CSV file, appended
    to when ``append``.
    """
    env: gym.Env = CausalWorldEnv(cfg.task, space=Space.A, seed=cfg.seed)
    if cfg.variant.new_goal_every_reset:
        env = NewGoalEveryReset(env, Space.A)
    rep_wrapper = None
    if cfg.variant.uses_representation:
        if cfg.rep_mode is RepMode.EPISODE:
            env = rep_wrapper = EpisodeRepresentation(
                env, rep.infer, rep.horizon, PretrainedActor(cfg.task), rep.constant
            )
        else:
            env = rep_wrapper = RepresentationObservation(env, rep.constant)
    if monitor is not None:
        env = Monitor(
            env,
            filename=str(monitor),
            info_keywords=("fractional_success",),
            override_existing=not append,
        )
    return env, rep_wrapper
