"""The agent of a run, assembled once for every stage that runs it: evaluation, causalcf-iter's
recordings and the training run's periodic scores. Its representation arm's parts
(:meth:`cftrain.common.representations.base.Representation.agent_parts`), an optional probe of
each episode's start, and its residual over the task's pretrained actor."""

from __future__ import annotations

import numpy as np

from cfdata.sim.actors import PretrainedActor
from cftrain.common.agent import AgentPolicy, EpisodeEncoder, Residual
from cftrain.common.config import TrainConfig


def residual_of(cfg: TrainConfig) -> Residual | None:
    """A residual run's warm start over its task's pretrained actor (None for other runs)."""
    if not cfg.residual:
        return None
    return Residual(PretrainedActor(cfg.task), cfg.residual_alpha, cfg.residual_form)


def build_agent(
    cfg: TrainConfig,
    model,
    rep,
    pool,
    constant: np.ndarray | None,
    seed: int,
    probe: EpisodeEncoder | None = None,
) -> AgentPolicy:
    """The SB3 ``model`` of run ``cfg`` as a policy: what its arm appends (``rep`` the CF model's
    representation or None, ``pool`` the arm's kept pool, ``constant`` the run's saved vector,
    ``seed`` the per-episode vectors' seed), ``probe`` run at each episode start (privileged),
    and its residual."""
    parts = cfg.arm.agent_parts(cfg, rep, seed, pool, constant)
    return AgentPolicy(
        model, parts.constant, probe, episode_rep=parts.episode_rep, residual=residual_of(cfg)
    )
