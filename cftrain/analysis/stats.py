"""Confidence intervals for results over training seeds and evaluation episodes.

A score table is ``(S, E)``: S training seeds (runs) by E evaluation episodes. The design is
crossed: every seed of every arm meets the same E episodes (the same starts, goals and
confounders), so a score is ``y[s, e] = mu + a_s + b_e + noise``: a seed effect, an episode
effect shared by every seed, and noise.

Every table's interval (``ci95`` of :func:`summary` and :func:`difference`) is a **two-way
random-effects interval** (:func:`two_way_interval`): the variance of the grand mean,
``var(a)/S + var(b)/E + var(noise)/(S E)``, estimated from the two-way ANOVA mean squares
(``(MS_seed + MS_episode - MS_residual) / (S E)``, each variance component kept at 0 or more),
with a Student t quantile at Satterthwaite's degrees of freedom. With three seeds and a large
seed effect the degrees of freedom fall towards 2 and the interval widens as it must. On
synthetic tables (episode SD 0.25, noise 0.05) it covers the true mean 0.93-0.95 of the time at
seed SDs 0.03, 0.1 and 0.2 (3 x 20) and 0.1 (5 x 100) (:func:`coverage`, in the tests), where
the crossed bootstrap covers 0.92 / 0.875 / 0.82 and 0.878 (400 tables each) and the
t-interval over seed means 0.685 / 0.905 / 0.955 and 0.925 (:func:`coverage`, seed 0).

The crossed bootstrap (:func:`bootstrap_ci`: seeds drawn with replacement and one set of episode
indices per replicate, shared by every seed) is kept beside it (``bootstrap95``); it shrinks the
seed variance by (S - 1) / S and has few distinct resamples for S = 3, so it undercovers when the
seed effect is large. ``t95`` is the t-interval over seed means: it speaks of the mean over
*these* episodes (the episode effect is shared by every seed mean and cancels from their spread).

Many contrasts: :func:`holm` adjusts their p-values (Holm's step-down, family-wise 5%).

Example:
    >>> import numpy as np
    >>> from cftrain.analysis.stats import holm, two_way_interval
    >>> a = np.array([[0.9, 0.8, 0.7], [0.6, 0.9, 0.8]])
    >>> lo, hi = two_way_interval(a)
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


def _mean_squares(y: np.ndarray) -> tuple[float, float, float]:
    """Two-way ANOVA mean squares of (S, E), S, E >= 2: seeds, episodes, residual."""
    s, e = y.shape
    m = y.mean()
    rows = y.mean(axis=1)
    cols = y.mean(axis=0)
    ms_seed = e * float(((rows - m) ** 2).sum()) / (s - 1)
    ms_episode = s * float(((cols - m) ** 2).sum()) / (e - 1)
    resid = y - rows[:, None] - cols[None, :] + m
    return ms_seed, ms_episode, float((resid**2).sum()) / ((s - 1) * (e - 1))


def _seed_terms(y: np.ndarray) -> list[tuple[float, int]]:
    """The seed part of the variance of a crossed table's mean, ``var(a) / S``, as
    Satterthwaite terms (value, degrees of freedom): ``(MS_seed - MS_residual) / (S E)``, kept
    at 0 or more; none for one seed."""
    s, e = y.shape
    if s < 2:
        return []
    if e < 2:
        return [(float(y.var(ddof=1)) / s, s - 1)]
    ms_seed, _, ms_resid = _mean_squares(y)
    if ms_seed <= ms_resid:
        return []
    return [(ms_seed / (s * e), s - 1), (-ms_resid / (s * e), (s - 1) * (e - 1))]


def _t_from_terms(mean: float, terms: list[tuple[float, int]], level: float):
    """``mean`` +- t(df) sqrt(V), V the sum of the terms, df Satterthwaite's; p of mean = 0."""
    var = sum(v for v, _ in terms)
    if var <= 0:
        return (mean, mean), float(mean == 0)
    df = var**2 / sum(v**2 / d for v, d in terms)
    half = float(scipy_stats.t.ppf(0.5 + level / 2, df) * np.sqrt(var))
    p = float(2 * scipy_stats.t.sf(abs(mean) / np.sqrt(var), df))
    return (mean - half, mean + half), p


def two_way_interval(scores: np.ndarray, level: float = 0.95) -> tuple[float, float] | None:
    """The two-way (seed + episode) random-effects interval of the mean of a crossed table
    ``scores`` (S, E), Satterthwaite's degrees of freedom; one seed or one episode: the
    t-interval over the other; None for a single value."""
    y = _table(scores)
    s, e = y.shape
    if y.size < 2:
        return None
    if s == 1 or e == 1:
        x = y.ravel()
        terms = [(float(x.var(ddof=1)) / x.size, x.size - 1)]
        return _t_from_terms(float(x.mean()), terms, level)[0]
    _, ms_episode, ms_resid = _mean_squares(y)
    terms = [(max(ms_episode, ms_resid) / (s * e), e - 1), *_seed_terms(y)]
    return _t_from_terms(float(y.mean()), terms, level)[0]


def two_way_difference(a: np.ndarray, b: np.ndarray, level: float = 0.95) -> dict:
    """``mean(a) - mean(b)`` for crossed tables (Sa, E) and (Sb, E) on the same E episodes,
    independent seeds: the variance is ``var_e(d_e) / E`` (``d_e`` the difference of the two
    arms' means on episode e: the episode effects cancel, the arm x episode interaction and the
    noise remain) plus each arm's seed part, Satterthwaite's degrees of freedom. Returns
    ``mean``, ``ci`` (None from one episode and one seed each) and ``p`` (two-sided, of a
    difference of 0)."""
    a, b = _table(a), _table(b)
    d = a.mean(axis=0) - b.mean(axis=0)
    mean = float(d.mean())
    terms = _seed_terms(a) + _seed_terms(b)
    if len(d) > 1:
        terms.append((float(d.var(ddof=1)) / len(d), len(d) - 1))
    if not terms and a.size == 1 and b.size == 1:
        return {"mean": mean, "ci": None, "p": None}
    ci, p = _t_from_terms(mean, terms, level)
    return {"mean": mean, "ci": list(ci), "p": p}


def summary(scores: np.ndarray, seed: int = 0) -> dict:
    """``mean``, ``ci95`` [lo, hi] (:func:`two_way_interval`; None from a single value),
    ``bootstrap95`` (the crossed bootstrap), ``t95`` (the t-interval over seed means; None for
    one seed), ``seeds`` and ``episodes`` of (S, E)."""
    scores = _table(scores)
    ci = two_way_interval(scores)
    boot = list(bootstrap_ci(scores, seed)) if scores.size > 1 else None
    t = t_interval(scores)
    return {
        "mean": float(scores.mean()),
        "ci95": list(ci) if ci is not None else None,
        "bootstrap95": boot,
        "t95": list(t) if t is not None else None,
        "seeds": int(scores.shape[0]),
        "episodes": int(scores.shape[1]),
    }


def difference(a: np.ndarray, b: np.ndarray, seed: int = 0, resamples: int = RESAMPLES) -> dict:
    """``mean(a) - mean(b)`` for tables (Sa, E) and (Sb, E) on the same E episodes.

    ``ci95`` and ``p`` (two-sided) are :func:`two_way_difference`'s. Beside them,
    ``bootstrap95``: the crossed bootstrap, seeds (independent training runs) drawn with
    replacement for each arm on its own, the episode indices drawn once per replicate and shared
    by both arms (the pairing); ``t95``: Welch's interval over seed means. A table of one row (a
    deterministic reference, e.g. the pretrained actor) is compared against the other arm's mean
    over all its seeds.
    """
    a, b = _table(a), _table(b)
    if a.shape[1] != b.shape[1]:
        raise ValueError(f"paired tables differ in episodes: {a.shape} vs {b.shape}")
    rng = np.random.default_rng(seed)
    e = a.shape[1]
    episodes = rng.integers(e, size=(resamples, e))
    reps = crossed_means(a, rng, resamples, episodes) - crossed_means(b, rng, resamples, episodes)
    one_value = a.size == 1 and b.size == 1
    two_way = two_way_difference(a, b)
    t = welch_interval(a.mean(axis=1), b.mean(axis=1))
    ci = two_way["ci"]
    return {
        "mean": float(a.mean() - b.mean()),
        "ci95": ci,
        "bootstrap95": None if one_value else list(_percentile(reps, 0.95)),
        "t95": list(t) if t is not None else None,
        "seeds": [int(a.shape[0]), int(b.shape[0])],
        "episodes": int(e),
        "p": two_way["p"],
        "excludes_zero": ci is not None and bool(ci[0] > 0 or ci[1] < 0),
    }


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
