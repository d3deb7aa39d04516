"""``shuffled``: a U from a fixed pool of training-distribution episodes (another episode's online
U), on the online schedule: the control for the wider input. The pool is built when the run
starts and saved with it (:mod:`cftrain.common.shuffle_pool`)."""

from __future__ import annotations

import numpy as np

from cftrain.common.episode_reps import Encoder
from cftrain.common.representations.base import Representation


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


class Shuffled(Representation):
    name = "shuffled"

    def episode_rep(self, cfg, rep, seed, pool) -> ShuffledRep:
        if pool is None:
            raise ValueError("the shuffled mode needs its run's shuffle pool")
        return ShuffledRep(pool, rep.horizon, seed)

    def pool(self, root, cfg, rep, build=False):
        from cftrain.common import shuffle_pool  # CausalWorld when built, kept off start-up

        if build:
            return shuffle_pool.load_or_build(root, cfg, rep)
        return shuffle_pool.load(root / shuffle_pool.FILE, rep.dim)


ARM = Shuffled()
