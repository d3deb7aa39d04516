"""What an agent appends to its observation, episode by episode: the protocol of the
representation arms that give a vector per step (:mod:`cftrain.common.representations`: online,
shuffled, oracle).

Each is a small state machine over one episode: ``reset(obs, info)`` gives the vector appended to
the first observation, ``step(obs, info)`` the one appended to each later observation. The same
objects run in training (:class:`cftrain.common.wrappers.AppendRepresentation`) and in evaluation
(:class:`cftrain.common.agent.AgentPolicy`), so both see exactly the same inputs.

Shapes: observations (D,) float32; every vector appended (width,) float32.
"""

from __future__ import annotations

from collections.abc import Callable
from typing import Protocol

import numpy as np

#: ``encoder(window (T, D)) -> U (R,)``.
Encoder = Callable[[np.ndarray], np.ndarray]


class EpisodeRep(Protocol):
    """What every representation mode is: ``reset``/``step`` give the vector (width,) appended
    to an episode's first and later observations; ``set_encoder`` takes a refitted CF model's
    encoder (those that encode nothing ignore it)."""

    width: int
    privileged: bool

    def reset(self, obs: np.ndarray, info: dict) -> np.ndarray: ...

    def step(self, obs: np.ndarray, info: dict) -> np.ndarray: ...

    def set_encoder(self, encoder: Encoder) -> None: ...
