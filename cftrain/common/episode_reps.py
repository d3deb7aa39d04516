"""What an agent appends to its observation, episode by episode: the representation modes that
know only what a deployed agent could know, and the oracle that knows the truth.

Each is a small state machine over one episode: ``reset(obs, info)`` gives the vector appended to
the first observation, ``step(obs, info)`` the one appended to each later observation. The same
objects run in training (:class:`cftrain.common.wrappers.AppendRepresentation`) and in evaluation
(:class:`cftrain.common.agent.AgentPolicy`), so both see exactly the same inputs.

- :class:`OnlineRep`: U inferred by the CF model from the agent's own first T observations of
  the episode, appended from the T-th observation on; zeros and an indicator of 0 before. No
  rewind, no twin, no simulator access.
- :class:`ShuffledRep`: a U from a fixed pool of training-distribution episodes, on the same
  schedule: the control for the wider input.
- :class:`OracleRep`: the true confounder values of the episode, normalised to [-1, 1] over
  their ranges (PRIVILEGED: the upper bound, what knowing them is worth).

Shapes: observations (D,) float32; every vector appended (width,) float32.
"""

from __future__ import annotations

from collections.abc import Callable
from typing import Protocol

import numpy as np

from cfdata.sim.ranges import ConfounderRange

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


class OnlineRep:
    """``[U, 1]`` from the T-th observation of the episode on, ``[0, 0]`` before: (R + 1,).

    U = ``encoder(first T observations)``, the agent's own, as they came.
    """

    privileged = False

    def __init__(self, encoder: Encoder, horizon: int, dim: int) -> None:
        self.encoder = encoder
        self.horizon = horizon
        self.dim = dim
        self.width = dim + 1
        self.window: list[np.ndarray] = []
        self.current: np.ndarray = np.zeros(self.width, np.float32)

    def set_encoder(self, encoder: Encoder) -> None:
        """A refitted CF model's encoder from the next episode's window on (a U already shown
        stays for its episode)."""
        self.encoder = encoder

    def reset(self, obs: np.ndarray, info: dict) -> np.ndarray:
        self.window = []
        self.current = np.zeros(self.width, np.float32)
        return self.step(obs, info)

    def step(self, obs: np.ndarray, info: dict) -> np.ndarray:
        if len(self.window) < self.horizon:
            self.window.append(np.asarray(obs, np.float32))
            if len(self.window) == self.horizon:
                u = np.asarray(self.encoder(np.stack(self.window)), np.float32)
                self.current = np.append(u, np.float32(1.0))
        return self.current


class ShuffledRep:
    """One U of a fixed pool (:mod:`cftrain.common.shuffle_pool`: online U of training-distribution
    episodes, saved with the run), drawn at random per episode and shown on the online
    schedule: ``[U, 1]`` from the T-th observation on, ``[0, 0]`` before: (R + 1,).

    The control for the wider input: the same kind of vector as ``online``, unrelated to the
    episode it is shown in. The episode's own observations are never encoded.
    """

    privileged = False

    def __init__(self, pool: np.ndarray, horizon: int, seed: int) -> None:
        self.pool = np.asarray(pool, np.float32)
        self.horizon = horizon
        self.width = self.pool.shape[1] + 1
        self.rng = np.random.default_rng(seed)
        self.seen = 0
        self.drawn: np.ndarray = np.zeros(self.width, np.float32)
        self.shown: np.ndarray = np.zeros(self.width, np.float32)

    def set_encoder(self, encoder: Encoder) -> None:
        """Nothing: the pool is fixed when the run starts."""

    def reset(self, obs: np.ndarray, info: dict) -> np.ndarray:
        self.seen = 0
        self.drawn = np.append(self.pool[self.rng.integers(len(self.pool))], np.float32(1.0))
        self.shown = np.zeros(self.width, np.float32)
        return self.step(obs, info)

    def step(self, obs: np.ndarray, info: dict) -> np.ndarray:
        self.seen += 1
        if self.seen == self.horizon:
            self.shown = self.drawn
        return self.shown


class OracleRep:
    """The episode's true confounder values (``info["confounders"]``), normalised over the
    training ``ranges`` and clipped to [-1, 1]: (len(ranges),). PRIVILEGED.

    A value outside the training ranges is shown as the nearest end of its range, never as an
    input the agent never saw; ``clipped`` counts the episodes where that happened.
    """

    privileged = True

    def __init__(self, ranges: tuple[ConfounderRange, ...]) -> None:
        self.ranges = ranges
        self.width = len(ranges)
        self.current = np.zeros(self.width, np.float32)
        self.clipped = 0

    def set_encoder(self, encoder: Encoder) -> None:
        """Nothing: the oracle encodes no observation."""

    def reset(self, obs: np.ndarray, info: dict) -> np.ndarray:
        values = info["confounders"]
        raw = np.array([r.normalise(values[r.target.value][0]) for r in self.ranges])
        self.current = np.clip(raw, -1.0, 1.0).astype(np.float32)
        self.clipped += bool((np.abs(raw) > 1.0 + 1e-9).any())
        return self.current

    def step(self, obs: np.ndarray, info: dict) -> np.ndarray:
        return self.current
