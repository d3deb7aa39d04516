"""Confidence intervals for results over training seeds and evaluation episodes.

A score table is ``(S, E)``: S training seeds (runs) by E evaluation episodes, the episodes paired
across arms (the same starts, goals and confounders for every arm). The bootstrap is
hierarchical: resample the seeds, then the episodes within each resampled seed, so that both the
spread between runs and the spread between episodes widen the interval.

Example:
    >>> a = np.array([[0.9, 0.8, 0.7], [0.6, 0.9, 0.8]])
    >>> lo, hi = bootstrap_ci(a, seed=0)
    >>> bool(lo <= a.mean() <= hi)
    True
"""

from __future__ import annotations

import numpy as np

RESAMPLES = 2000


def _resampled_means(scores: np.ndarray, rng: np.random.Generator, n: int) -> np.ndarray:
    s, e = scores.shape
    seeds = rng.integers(s, size=(n, s))
    episodes = rng.integers(e, size=(n, s, e))
    return scores[seeds[..., None], episodes].mean(axis=(1, 2))


def bootstrap_ci(
    scores: np.ndarray, seed: int = 0, level: float = 0.95, resamples: int = RESAMPLES
) -> tuple[float, float]:
    """Percentile interval of the mean of ``scores`` (S, E)."""
    scores = np.atleast_2d(np.asarray(scores, np.float64))
    means = _resampled_means(scores, np.random.default_rng(seed), resamples)
    tail = (1 - level) / 2 * 100
    lo, hi = np.percentile(means, [tail, 100 - tail])
    return float(lo), float(hi)


def summary(scores: np.ndarray, seed: int = 0) -> dict:
    """``mean``, ``ci95`` [lo, hi] (None from a single value: no interval can be drawn),
    ``seeds`` and ``episodes`` of a score table (S, E)."""
    scores = np.atleast_2d(np.asarray(scores, np.float64))
    ci = list(bootstrap_ci(scores, seed)) if scores.size > 1 else None
    return {
        "mean": float(scores.mean()),
        "ci95": ci,
        "seeds": int(scores.shape[0]),
        "episodes": int(scores.shape[1]),
    }


def paired_difference(a: np.ndarray, b: np.ndarray, seed: int = 0) -> dict:
    """``a - b`` for paired tables (the same seeds and episodes): its mean, 95% CI and whether the
    interval excludes zero."""
    a, b = np.atleast_2d(a), np.atleast_2d(b)
    if a.shape != b.shape:
        raise ValueError(f"paired tables differ in shape: {a.shape} vs {b.shape}")
    out = summary(a - b, seed)
    ci = out["ci95"]
    out["excludes_zero"] = ci is not None and bool(ci[0] > 0 or ci[1] < 0)
    return out
