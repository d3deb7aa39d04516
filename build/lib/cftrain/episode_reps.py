"""What an agent appends to its observation, episode by episode: the representation modes that
know only what a deployed agent could know, and the oracle that knows the truth.

Each is a small state machine over one episode: ``reset(obs, info)`` gives the vector appended to
the first observation, ``step(obs, info)`` the one appended to each later observation. The same
objects run in training (:class:`cftrain.wrappers.AppendRepresentation`) and in evaluation
(:class:`cftrain.agent.AgentPolicy`), so both see exactly the same inputs.

- :class:`OnlineRep`: U inferred by the CF model from the agent's own first T observations of
  the episode, appended from the T-th observation on; zeros and an indicator of 0 before. No
  rewind, no twin, no simulator access.
- :class:`ShuffledRep`: the online U of another (earlier) episode, on the same schedule: the
  control for the wider input.
- :class:`OracleRep`: the true confounder values of the episode, normalised to [-1, 1] over
  their ranges (PRIVILEGED: the upper bound, what knowing them is worth).
- :class:`ConstantRep`: the paper's one vector.

Shapes: observations (D,) float32; every vector appended (width,) float32.
"""

from __future__ import annotations

from collections import deque
from collections.abc import Callable

import numpy as np

from cfdata.ranges import ConfounderRange

#: ``encoder(window (T, D)) -> U (R,)``.
Encoder = Callable[[np.ndarray], np.ndarray]


class ConstantRep:
    """The paper's representation: one vector (R,) on every observation."""

    privileged = False

    def __init__(self, u: np.ndarray) -> None:
        self.u = np.asarray(u, np.float32)
        self.width = len(self.u)

    def reset(self, obs: np.ndarray, info: dict) -> np.ndarray:
        return self.u

    def step(self, obs: np.ndarray, info: dict) -> np.ndarray:
        return self.u


class OnlineRep:
    """``[U, 1]`` from the T-th observation of the episode on, ``[0, 0]`` before: (R + 1,).

    U = ``encoder(first T observations)``, the agent's own, as they came.
    """

    privileged = False

    def __init__(self, encoder: Encoder, horizon: int, dim: int) -> None:
        self.encoder, self.horizon, self.dim = encoder, horizon, dim
        self.width = dim + 1
        self.window: list[np.ndarray] = []
        self.current: np.ndarray = np.zeros(self.width, np.float32)
        #: U of each episode that reached T observations, oldest first (read by ShuffledRep).
        self.done: deque[np.ndarray] = deque(maxlen=1000)

    def reset(self, obs: np.ndarray, info: dict) -> np.ndarray:
        self.window = []
        self.current = np.zeros(self.width, np.float32)
        return self.step(obs, info)

    def step(self, obs: np.ndarray, info: dict) -> np.ndarray:
        if len(self.window) < self.horizon:
            self.window.append(np.asarray(obs, np.float32))
            if len(self.window) == self.horizon:
                u = np.asarray(self.encoder(np.stack(self.window)), np.float32)
                self.done.append(u)
                self.current = np.append(u, np.float32(1.0))
        return self.current


class ShuffledRep:
    """The online U of a randomly drawn earlier episode, on the online schedule: (R + 1,).

    The episode's own U is computed (so that later episodes can draw it) but never shown; before
    any earlier episode has one, the indicator stays 0.
    """

    privileged = False

    def __init__(self, online: OnlineRep, seed: int) -> None:
        self.online = online
        self.width = online.width
        self.rng = np.random.default_rng(seed)
        self.shown: np.ndarray = np.zeros(self.width, np.float32)
        self._pool = 0

    def reset(self, obs: np.ndarray, info: dict) -> np.ndarray:
        self._pool = len(self.online.done)  # earlier episodes only
        self.shown = np.zeros(self.width, np.float32)
        self.online.reset(obs, info)
        return self._shown()

    def step(self, obs: np.ndarray, info: dict) -> np.ndarray:
        self.online.step(obs, info)
        return self._shown()

    def _shown(self) -> np.ndarray:
        if self.online.current[-1] == 1.0 and self.shown[-1] == 0.0 and self._pool:
            other = list(self.online.done)[int(self.rng.integers(self._pool))]
            self.shown = np.append(other, np.float32(1.0))
        return self.shown


class OracleRep:
    """The episode's true confounder values (``info["confounders"]``), normalised over
    ``ranges``: (len(ranges),). PRIVILEGED."""

    privileged = True

    def __init__(self, ranges: tuple[ConfounderRange, ...]) -> None:
        self.ranges = ranges
        self.width = len(ranges)
        self.current = np.zeros(self.width, np.float32)

    def reset(self, obs: np.ndarray, info: dict) -> np.ndarray:
        values = info["confounders"]
        self.current = np.array(
            [r.normalise(values[r.target.value][0]) for r in self.ranges], np.float32
        )
        return self.current

    def step(self, obs: np.ndarray, info: dict) -> np.ndarray:
        return self.current
