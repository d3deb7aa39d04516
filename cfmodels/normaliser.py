"""Per-dim statistics from the training triplets: z-scores and the dims that move."""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

#: A dim whose values never vary more than this within a window counts as constant.
MOVING_EPS = 1e-6


def moving_dims(*windows: np.ndarray) -> np.ndarray:
    """(D,) bool: dims that change within some window. Each window array is (N, T, D)."""
    ranges = [(w.max(axis=1) - w.min(axis=1)).max(axis=0) for w in windows if w.shape[1] > 1]
    return np.maximum.reduce(ranges) > MOVING_EPS


@dataclass(frozen=True)
class Normaliser:
    """``mean`` and ``std`` (D,) float32; ``moving`` (D,) bool, the dims that change within AB or
    D. Constant dims keep ``std = 1`` so that they pass through unchanged."""

    mean: np.ndarray
    std: np.ndarray
    moving: np.ndarray

    @classmethod
    def fit(cls, ab: np.ndarray, c: np.ndarray, d: np.ndarray, scale: bool = True) -> Normaliser:
        """Statistics of every frame of AB (N, T, D), C (N, D) and D (N, T-1, D)."""
        dim = ab.shape[-1]
        moving = moving_dims(ab, d)
        if not scale:
            return cls(np.zeros(dim, np.float32), np.ones(dim, np.float32), moving)
        frames = np.concatenate([ab.reshape(-1, dim), c, d.reshape(-1, dim)]).astype(np.float64)
        mean = frames.mean(axis=0)
        std = frames.std(axis=0)
        std = np.where(std > MOVING_EPS, std, 1.0)
        return cls(mean.astype(np.float32), std.astype(np.float32), moving)
