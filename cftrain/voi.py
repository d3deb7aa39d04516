"""The value-of-information map, before any learning: does the best knob setting of the
pretrained actor depend on the confounders?

For each task, each cell of a mass x friction grid and each knob (:mod:`cftrain.knobs`), every
knob value is scored on the same seeded episodes of that cell (paired), over a horizon where the
knob acts. The value of information of a knob is

    VoI = mean over cells of S(cell, best value for the cell)  -  mean over cells of S(cell, the
          best single value)

what knowing the cell is worth to that knob. Choosing the best of noisy means biases that upwards,
so the figure is cross-validated: values chosen on half of each cell's episodes, scored on the
other half, averaged over random halvings. Its 95% interval is a bootstrap over paired episodes
that keeps the halves apart: each replicate splits every cell's episodes at random, resamples
each half with replacement on its own, chooses on one and scores on the other (both ways).

A setting **has value** (:data:`VALUE`) when its VoI is at least 0.04, the interval's lower bound
is above 0 and the best value per cell (on all episodes) moves monotonically with mass or with
friction.

Layout: scores ``(C, K, E)``: C cells, K knob values, E paired episodes.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from cfdata.sim.ranges import ConfounderRange
from cftrain.protocols import ConfounderProtocol

#: The bar a knob's VoI must clear to count as value.
VALUE = 0.04


@dataclass(frozen=True)
class Grid:
    """Bin edges of block mass and floor friction: ``len(mass) - 1`` x ``len(friction) - 1``
    cells, mass-major."""

    mass: tuple[float, ...]
    friction: tuple[float, ...]

    @property
    def shape(self) -> tuple[int, int]:
        return len(self.mass) - 1, len(self.friction) - 1

    def protocols(self) -> list[ConfounderProtocol]:
        out = []
        for m0, m1 in zip(self.mass, self.mass[1:], strict=False):
            for f0, f1 in zip(self.friction, self.friction[1:], strict=False):
                ranges = (
                    ConfounderRange("block_mass", m0, m1),
                    ConfounderRange("floor_friction", f0, f1),
                )
                out.append(ConfounderProtocol(f"m{m0:g}-{m1:g}_f{f0:g}-{f1:g}", ranges))
        return out


def _choose_and_score(pick: np.ndarray, score: np.ndarray) -> float:
    """Values chosen on ``pick`` (C, K) means, scored on ``score`` (C, K) means: per-cell
    choice minus the single best value."""
    rows = np.arange(len(pick))
    return float(
        score[rows, pick.argmax(axis=1)].mean() - score[:, pick.mean(axis=0).argmax()].mean()
    )


def _halves(e: int, rng: np.random.Generator, cells: int) -> tuple[np.ndarray, np.ndarray]:
    """Per cell, a random split of the E episodes: indices (C, E // 2) and (C, E - E // 2)."""
    order = np.argsort(rng.random((cells, e)), axis=1)
    return order[:, : e // 2], order[:, e // 2 :]


def _means(scores: np.ndarray, idx: np.ndarray) -> np.ndarray:
    """(C, K) means of ``scores`` (C, K, E) over the episodes ``idx`` (C, n) of each cell."""
    return np.take_along_axis(scores, idx[:, None, :], axis=2).mean(axis=2)


def cross_validated(
    scores: np.ndarray, seed: int = 0, splits: int = 200, resamples: int = 2000
) -> dict:
    """The cross-validated VoI of ``scores`` (C, K, E), its bootstrap 95% interval and the
    in-sample figure (biased upwards)."""
    scores = np.asarray(scores, np.float64)
    c, _, e = scores.shape
    if e < 4:
        raise ValueError("need at least 4 episodes per cell to cross-validate")
    rng = np.random.default_rng(seed)

    def both_ways(a: np.ndarray, b: np.ndarray) -> float:
        ma, mb = _means(scores, a), _means(scores, b)
        return (_choose_and_score(ma, mb) + _choose_and_score(mb, ma)) / 2

    point = np.mean([both_ways(*_halves(e, rng, c)) for _ in range(splits)])
    reps = np.empty(resamples)
    for r in range(resamples):
        a, b = _halves(e, rng, c)
        a = np.take_along_axis(a, rng.integers(a.shape[1], size=a.shape), axis=1)
        b = np.take_along_axis(b, rng.integers(b.shape[1], size=b.shape), axis=1)
        reps[r] = both_ways(a, b)
    means = scores.mean(axis=2)
    return {
        "voi": float(point),
        "ci95": [float(np.percentile(reps, 2.5)), float(np.percentile(reps, 97.5))],
        "in_sample": _choose_and_score(means, means),
    }


def monotone(best: np.ndarray) -> dict:
    """Whether the best value per cell, ``best`` (M, F) over the mass x friction grid, moves
    monotonically with mass (the same direction in every friction column) or with friction (in
    every mass row), and is not the same everywhere along it."""

    def along(x: np.ndarray) -> bool:
        d = np.diff(x, axis=0)
        return bool(d.any()) and bool((d >= 0).all() or (d <= 0).all())

    return {"mass": along(best), "friction": along(best.T)}


def knob_voi(values: list[float], scores: np.ndarray, grid: Grid, seed: int = 0) -> dict:
    """One knob: per-cell means, the best value per cell, the single best value, the VoI with
    its interval, monotonicity and the verdict."""
    means = scores.mean(axis=2)
    best = np.asarray(values)[means.argmax(axis=1)]  # ties: the first (a saturated cell)
    cv = cross_validated(scores, seed)
    mono = monotone(best.reshape(grid.shape))
    return {
        "values": list(values),
        "means": means.round(4).tolist(),
        "best_per_cell": best.tolist(),
        "best_single": float(values[int(means.mean(axis=0).argmax())]),
        **cv,
        "monotone": mono,
        "has_value": bool(
            cv["voi"] >= VALUE and cv["ci95"][0] > 0 and (mono["mass"] or mono["friction"])
        ),
    }


def cell_actors(task: str, knobs: dict[str, list[float]]) -> dict:
    """name -> policy of every knob value of one cell (value 1 is the pretrained actor, run
    once as ``pretrained``), plus the floor ``hold``."""
    from cfdata.sim.actors import PretrainedActor
    from cftrain.knobs import HoldStill, KnobActor

    base = PretrainedActor(task)
    actors: dict = {"hold": HoldStill(), "pretrained": base}
    for kind, values in knobs.items():
        for v in values:
            if v != 1.0:
                actors[f"{kind}={v:g}"] = KnobActor(base, kind, v)
    return actors


def actor_key(kind: str, value: float) -> str:
    return "pretrained" if value == 1.0 else f"{kind}={value:g}"


def score_cell(
    task: str,
    protocol: ConfounderProtocol,
    seeds: list[int],
    knobs: dict[str, list[float]],
    horizon: int,
) -> dict:
    """Every actor of :func:`cell_actors` on the same seeded episodes of one cell: name ->
    full-integrated fractional success over ``horizon`` steps (E,), and the confounders."""
    from cftrain.confounder_eval import EpisodeWorld, run_episode

    world = EpisodeWorld(protocol, task)
    actors = cell_actors(task, knobs)
    out: dict = {name: [] for name in actors}
    confounders = []
    try:
        for s in seeds:
            for name, actor in actors.items():
                row = run_episode(world, actor, s, steps=horizon)
                out[name].append(row["full_integrated"])
            confounders.append(row["confounders"])
    finally:
        world.close()
    return {"scores": out, "confounders": confounders, "seeds": list(seeds)}
