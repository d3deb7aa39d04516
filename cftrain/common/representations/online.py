"""``online``: U inferred by the CF model from the agent's own first T observations of the
episode, appended from the T-th observation on; zeros and an indicator of 0 before. No rewind,
no twin, no simulator access."""

from __future__ import annotations

import numpy as np

from cftrain.common.episode_reps import Encoder
from cftrain.common.representations.base import Representation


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


class Online(Representation):
    name = "online"

    def episode_rep(self, cfg, rep, seed, pool) -> OnlineRep:
        return OnlineRep(rep.infer, rep.horizon, rep.dim)


ARM = Online()
