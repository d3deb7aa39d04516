"""In-memory records shared by the writer and the reader: episodes and triplets."""

from __future__ import annotations

from dataclasses import dataclass, field
from enum import StrEnum

import numpy as np

from cfdata.data.interventions import InterventionEvent


class Role(StrEnum):
    FACTUAL = "factual"
    COUNTERFACTUAL = "counterfactual"
    PLAIN = "plain"


@dataclass(frozen=True, eq=False)
class Episode:
    """One recorded episode: ``steps`` actions and ``steps + 1`` observations.

    Shapes: ``observations`` (N+1, D) float32, ``actions`` (N, A) float32, ``rewards`` (N,),
    ``fractional_success`` (N,), ``times`` (N+1,) seconds from the episode start.
    ``observations[0]`` is the reset observation; ``actions[i]`` led to ``observations[i+1]``.
    """

    episode: int
    role: Role
    seed: int
    task: str
    actor: str
    observations: np.ndarray
    actions: np.ndarray
    rewards: np.ndarray
    fractional_success: np.ndarray
    times: np.ndarray
    triplet: int = -1
    confounders: dict[str, tuple[float, ...]] = field(default_factory=dict)
    world_params: dict = field(default_factory=dict)
    task_params: dict = field(default_factory=dict)
    initial_state: dict = field(default_factory=dict)
    interventions: tuple[InterventionEvent, ...] = ()

    def __len__(self) -> int:
        return len(self.actions)

    def __repr__(self) -> str:
        return (
            f"Episode(episode={self.episode}, role={self.role.value}, steps={len(self)}, "
            f"observations={self.observations.shape}, actions={self.actions.shape}, "
            f"triplet={self.triplet}, interventions={len(self.interventions)})"
        )


@dataclass(frozen=True)
class TripletLink:
    """Where a triplet's AB, C and D lie in the recorded episodes."""

    index: int
    seed: int
    factual_episode: int
    ab_start: int
    ab_length: int
    counterfactual_episode: int
    c_index: int
    d_length: int
    intervention_target: str
    confounders: dict[str, tuple[float, ...]] = field(default_factory=dict)
    #: The do-intervention: its position in the counterfactual episode's ``interventions``
    #: (-1: none recorded).
    intervention_event: int = -1


@dataclass(frozen=True, eq=False)
class Triplet:
    """A CoPhy triplet: factual window AB (T, D), intervened start C (D,), its future D (T-1, D).

    ``intervention`` is the do-intervention that turned A into C; ``confounders`` are the
    latched confounder values (for evaluation only: a model must infer them from AB).
    """

    index: int
    seed: int
    ab: np.ndarray
    c: np.ndarray
    d: np.ndarray
    intervention: InterventionEvent | None
    confounders: dict[str, tuple[float, ...]]
    factual_episode: int
    counterfactual_episode: int

    def __repr__(self) -> str:
        target = self.intervention.intervention.target.value if self.intervention else None
        return (
            f"Triplet(index={self.index}, ab={self.ab.shape}, c={self.c.shape}, "
            f"d={self.d.shape}, intervention={target}, confounders={self.confounders})"
        )
