"""Confidence intervals for results over training seeds and evaluation episodes.

A score table is ``(S, E)``: S training seeds (runs) by E evaluation episodes. The design is
crossed: every seed of every arm meets the same E episodes (the same starts, goals and
confounders). The bootstrap respects that: each replicate draws S seeds with replacement and
**one** set of E episode indices, shared by every seed (and, for a difference, by both arms).
Drawing episodes independently within each seed would divide the episode variance by S and give
intervals that are too narrow (on 3 x 20 tables with a shared episode effect, 0.75 coverage
instead of 0.95, against 0.92 for this bootstrap: :func:`coverage` measures it).

With few seeds a percentile bootstrap over seeds has few distinct resamples (10 for S = 3) and
shrinks the seed variance by (S - 1) / S, so :func:`summary` also reports a t-interval over the
seed means (``t95``). That interval speaks of the mean over *these* episodes (the episode effect
is shared by every seed mean and cancels from their spread); the bootstrap one also generalises
over episodes.

Many contrasts: :func:`holm` adjusts their p-values (Holm's step-down, family-wise 5%).

Example:
    >>> a = np.array([[0.9, 0.8, 0.7], [0.6, 0.9, 0.8]])
    >>> lo, hi = bootstrap_ci(a, seed=0)
    >>> bool(lo <= a.mean() <= hi)
    True
    >>> holm([0.01, 0.04, 0.03])
    [0.03, 0.06, 0.06]
"""

from __future__ import annotations

import numpy as np
from scipy import stats as scipy_stats

RESAMPLES = 2000
#: A cell needs this many episodes per seed before its interval is marked significant.
MIN_EPISODES_FOR_STARS = 10


def _table(scores) -> np.ndarray:
    return np.atleast_2d(np.asarray(scores, np.float64))


def _resampled_means(scores: np.ndarray, seeds: np.ndarray, episodes: np.ndarray) -> np.ndarray:
    """Means of ``scores`` (S, E) over replicates: ``seeds`` (n, S'), ``episodes`` (n, E)."""
    return scores[seeds[:, :, None], episodes[:, None, :]].mean(axis=(1, 2))


def crossed_means(
    scores: np.ndarray, rng: np.random.Generator, n: int, episodes: np.ndarray | None = None
) -> np.ndarray:
    """(n,) bootstrap means of a crossed table (S, E): seeds drawn with replacement, one set of
    episode indices per replicate shared by every seed (``episodes`` (n, E) if given)."""
    s, e = scores.shape
    if episodes is None:
        episodes = rng.integers(e, size=(n, e))
    return _resampled_means(scores, rng.integers(s, size=(n, s)), episodes)


def _percentile(values: np.ndarray, level: float) -> tuple[float, float]:
    tail = (1 - level) / 2 * 100
    lo, hi = np.percentile(values, [tail, 100 - tail])
    return float(lo), float(hi)


def bootstrap_ci(
    scores: np.ndarray, seed: int = 0, level: float = 0.95, resamples: int = RESAMPLES
) -> tuple[float, float]:
    """Percentile interval of the mean of a crossed table ``scores`` (S, E)."""
    means = crossed_means(_table(scores), np.random.default_rng(seed), resamples)
    return _percentile(means, level)


def t_interval(scores: np.ndarray, level: float = 0.95) -> tuple[float, float] | None:
    """Student-t interval over the S seed means of ``scores`` (S, E), or None for one seed."""
    means = _table(scores).mean(axis=1)
    if len(means) < 2:
        return None
    half = scipy_stats.t.ppf(0.5 + level / 2, len(means) - 1) * means.std(ddof=1)
    half /= np.sqrt(len(means))
    return float(means.mean() - half), float(means.mean() + half)


def welch_interval(a: np.ndarray, b: np.ndarray, level: float = 0.95) -> tuple[float, float] | None:
    """Welch's t-interval of ``mean(a) - mean(b)`` for two independent samples of seed means
    (a sample of one value counts as a constant); None when neither has two values."""
    a, b = np.asarray(a, np.float64), np.asarray(b, np.float64)
    parts = [(x.var(ddof=1) / len(x), len(x) - 1) for x in (a, b) if len(x) > 1]
    if not parts:
        return None
    var = sum(v for v, _ in parts)
    diff = float(a.mean() - b.mean())
    if var == 0:
        return diff, diff
    df = var**2 / sum(v**2 / d for v, d in parts)
    half = float(scipy_stats.t.ppf(0.5 + level / 2, df) * np.sqrt(var))
    return diff - half, diff + half


def summary(scores: np.ndarray, seed: int = 0) -> dict:
    """``mean``, ``ci95`` [lo, hi] (crossed bootstrap; None from a single value), ``t95`` (the
    t-interval over seed means; None for one seed), ``seeds`` and ``episodes`` of (S, E)."""
    scores = _table(scores)
    ci = list(bootstrap_ci(scores, seed)) if scores.size > 1 else None
    t = t_interval(scores)
    return {
        "mean": float(scores.mean()),
        "ci95": ci,
        "t95": list(t) if t is not None else None,
        "seeds": int(scores.shape[0]),
        "episodes": int(scores.shape[1]),
    }


def _p_value(replicates: np.ndarray) -> float:
    """Two-sided bootstrap p-value of "the difference is 0": twice the smaller tail mass."""
    n = len(replicates)  # (count + 1) / (n + 1): never exactly 0 from n replicates
    below, above = np.sum(replicates <= 0), np.sum(replicates >= 0)
    return float(min(1.0, 2 * (min(below, above) + 1) / (n + 1)))


def difference(a: np.ndarray, b: np.ndarray, seed: int = 0, resamples: int = RESAMPLES) -> dict:
    """``mean(a) - mean(b)`` for tables (Sa, E) and (Sb, E) on the same E episodes.

    Seeds are independent training runs, drawn with replacement for each arm on its own; the
    episode indices are drawn once per replicate and shared by both arms (the pairing). A table
    of one row (a deterministic reference, e.g. the pretrained actor) is compared against the
    other arm's mean over all its seeds. Returns the summary fields plus ``p`` (two-sided
    bootstrap p-value) and ``excludes_zero``.
    """
    a, b = _table(a), _table(b)
    if a.shape[1] != b.shape[1]:
        raise ValueError(f"paired tables differ in episodes: {a.shape} vs {b.shape}")
    rng = np.random.default_rng(seed)
    e = a.shape[1]
    episodes = rng.integers(e, size=(resamples, e))
    reps = crossed_means(a, rng, resamples, episodes) - crossed_means(b, rng, resamples, episodes)
    one_value = a.size == 1 and b.size == 1
    ci = None if one_value else list(_percentile(reps, 0.95))
    t = welch_interval(a.mean(axis=1), b.mean(axis=1))
    return {
        "mean": float(a.mean() - b.mean()),
        "ci95": ci,
        "t95": list(t) if t is not None else None,
        "seeds": [int(a.shape[0]), int(b.shape[0])],
        "episodes": int(e),
        "p": None if one_value else _p_value(reps),
        "excludes_zero": ci is not None and bool(ci[0] > 0 or ci[1] < 0),
    }


def paired_difference(a: np.ndarray, b: np.ndarray, seed: int = 0) -> dict:
    """``a - b`` for tables of the same shape (the same seeds and episodes); see
    :func:`difference`."""
    a, b = _table(a), _table(b)
    if a.shape != b.shape:
        raise ValueError(f"paired tables differ in shape: {a.shape} vs {b.shape}")
    return difference(a, b, seed)


def holm(p_values: list[float]) -> list[float]:
    """Holm's step-down adjusted p-values (family-wise error), in the order given."""
    p = np.asarray(p_values, np.float64)
    order = np.argsort(p)
    adjusted = np.empty_like(p)
    running = 0.0
    for rank, i in enumerate(order):
        running = max(running, min(1.0, (len(p) - rank) * p[i]))
        adjusted[i] = running
    return [round(float(x), 12) for x in adjusted]


def coverage(
    method,
    seeds: int = 3,
    episodes: int = 20,
    seed_sd: float = 0.03,
    episode_sd: float = 0.2,
    noise_sd: float = 0.05,
    tables: int = 400,
    seed: int = 0,
) -> float:
    """How often ``method(table) -> (lo, hi)`` covers the true mean (0) of synthetic crossed
    tables ``y[s, e] = a_s + b_e + noise`` with known seed, episode and noise components."""
    rng = np.random.default_rng(seed)
    hits = 0
    for _ in range(tables):
        y = (
            rng.normal(0, seed_sd, (seeds, 1))
            + rng.normal(0, episode_sd, (1, episodes))
            + rng.normal(0, noise_sd, (seeds, episodes))
        )
        lo, hi = method(y)
        hits += lo <= 0 <= hi
    return hits / tables
