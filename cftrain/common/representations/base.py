"""What a representation arm is: the interface every module of
:mod:`cftrain.common.representations` implements, and the parts it hands the stages.

The heavy modules an arm builds with (gymnasium's wrappers, the agent, CausalWorld's evaluation
pipeline) are imported inside the methods that use them, so that listing and checking the arms
(``cftrain sac --help``, config validation) costs no import of gymnasium or torch.
"""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import dataclass
from pathlib import Path
from typing import TYPE_CHECKING, ClassVar

import numpy as np

if TYPE_CHECKING:
    import gymnasium as gym

    from cfmodels.rep import CausalRepresentation
    from cftrain.common.agent import AgentPolicy, EpisodeEncoder
    from cftrain.common.config import TrainConfig
    from cftrain.common.episode_reps import EpisodeRep


@dataclass(frozen=True)
class AgentParts:
    """What an :class:`~cftrain.common.agent.AgentPolicy` appends to its observation: a fixed
    vector ``constant`` (R,) (None: nothing), or an ``episode_rep`` giving one per step."""

    constant: np.ndarray | None = None
    episode_rep: EpisodeRep | None = None

    @property
    def width(self) -> int:
        """The width of what is appended: what the SB3 model's observation has beyond D."""
        if self.episode_rep is not None:
            return self.episode_rep.width
        return 0 if self.constant is None else len(self.constant)


@dataclass(frozen=True)
class Pipeline:
    """An evaluation pipeline of an arm's own: ``make(**kwargs)`` builds CausalWorld's
    ``EvaluationPipeline`` from its keyword arguments; ``extras()`` is added to each protocol's
    scores once it has run."""

    make: Callable[..., object]
    extras: Callable[[], dict] = dict


class Representation:
    """One arm. Subclasses set the class attributes and override what differs.

    ``name``: the ``--rep-mode``; ``needs_cf_model``: it
    goes with cf-intervene, causalcf-iter and transfer (else with intervene, no-intervene);
    ``privileged``: it knows what a deployed agent cannot (its labels say so);
    ``needs_confounder_range``: it reads the true values of the run's ranged confounders.
    """

    name: ClassVar[str]
    needs_cf_model: ClassVar[bool] = True
    privileged: ClassVar[bool] = False
    needs_confounder_range: ClassVar[bool] = False

    def __repr__(self) -> str:
        return f"<representation arm {self.name}>"

    # -- training --------------------------------------------------------------------------
    def episode_rep(
        self, cfg: TrainConfig, rep: CausalRepresentation | None, seed: int, pool
    ) -> EpisodeRep | None:
        """The per-episode state machine (:mod:`cftrain.common.episode_reps`) of an arm that
        gives a vector per step; None for the arms with a fixed vector."""
        return None

    def wrap(
        self, env: gym.Env, cfg: TrainConfig, rep: CausalRepresentation | None, pool
    ) -> gym.Wrapper | None:
        """The training env's representation wrapper around ``env`` (None: ``env`` as it is).
        By default it appends :meth:`episode_rep`'s vectors."""
        from cftrain.common.wrappers import AppendRepresentation  # gymnasium, kept off start-up

        return AppendRepresentation(env, self.episode_rep(cfg, rep, cfg.seed, pool))

    def pool(
        self, root: Path, cfg: TrainConfig, rep: CausalRepresentation | None, build: bool = False
    ) -> np.ndarray | None:
        """What the arm keeps in its run folder ``root`` (the shuffled control's pool), read,
        or with ``build`` made when missing; None for the arms that keep nothing."""
        return None

    # -- the agent, at evaluation and in causalcf-iter's recordings ------------------------
    def agent_parts(
        self,
        cfg: TrainConfig,
        rep: CausalRepresentation | None,
        seed: int,
        pool,
        constant: np.ndarray | None,
    ) -> AgentParts:
        """What the agent appends: by default :meth:`episode_rep`'s vectors (``constant``, the
        run's saved vector, is for the arms with a fixed one)."""
        return AgentParts(episode_rep=self.episode_rep(cfg, rep, seed, pool))

    def recording_encoder(
        self, cfg: TrainConfig, rep: CausalRepresentation
    ) -> EpisodeEncoder | None:
        """The probe the agent runs at each episode start when it records causalcf-iter's
        triplets (None: it runs none)."""
        return None

    def pipeline(
        self,
        agent: AgentPolicy,
        rep: CausalRepresentation | None,
        cfg: TrainConfig,
        task: str,
        seed: int,
    ) -> Pipeline | None:
        """The evaluation pipeline that starts each episode as the arm needs; None: CausalWorld's
        own. By default an arm with per-episode vectors begins each episode with the truth of
        its ranged confounders (PRIVILEGED: read from pybullet; only an arm that
        ``needs_confounder_range`` uses it)."""
        if agent.episode_rep is None:
            return None
        from cfdata.sim.pipeline import episode_pipeline  # CausalWorld
        from cftrain.common.probing import true_confounders

        names = [r.target.value for r in cfg.confounder_range]

        def on_start(obs, env) -> None:
            agent.begin(obs, {"confounders": true_confounders(env, names)} if names else {})

        return Pipeline(lambda **kwargs: episode_pipeline(on_start, **kwargs))


class FixedVector(Representation):
    """An arm whose agent sees one vector at a time, set by its wrapper (or nothing)."""

    def agent_parts(self, cfg, rep, seed, pool, constant) -> AgentParts:
        return AgentParts(constant=constant)
