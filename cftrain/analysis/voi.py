"""The value-of-information map, before any learning: does the best knob setting of the
pretrained actor depend on the confounders?

For each task, each cell of a mass x friction grid and each knob (:mod:`cftrain.common.knobs`),
every knob value is scored on the same seeded episodes of that cell (paired), over a horizon where
the knob acts. The value of information of a knob is

    VoI = mean over cells of S(cell, best value for the cell)  -  mean over cells of S(cell, the
          best single value)

what knowing the cell is worth to that knob. Choosing the best of noisy means biases that upwards,
so the figure is cross-validated: values chosen on half of each cell's episodes, scored on the
other half, averaged over random halvings. Its 95% interval is a bootstrap over paired episodes:
each replicate draws every cell's episodes with replacement (an episode's scores for every value
together) and recomputes the figure, averaged over 20 halvings that keep each drawn episode on
one side; the interval is the replicates' 2.5-97.5% spread about their median, placed on the
figure (on 60 tables with a VoI of 0.06 planted on the effort knob's noise it covers the
figures' mean 0.97 of the time and has its lower bound above 0 in 0.82, against 0.95 and 0.55
for the plain percentiles; at a VoI of 0, above 0 in none). (The earlier interval, one halving
per replicate with each half resampled on its own, ``interval="halves"``, carried one halving's
randomness that the point figure averages away: on the map's own noise it was about twice as
wide as the figure's spread.)

A setting **has value** (:data:`VALUE`) when its VoI is at least 0.04, the interval's lower bound
is above 0 and the best value per cell (on all episodes) moves monotonically with mass or with
friction. Its verdict (:func:`verdict`) is "has value", "no value" or, when the knob's changed
fraction (:mod:`cftrain.common.manipulation`: how often it changes the torque the motors receive) is
below 0.25, "inert": a knob without authority cannot show what knowing the cell is worth.
:func:`planted` and :func:`detection_rate` measure the instrument's power on a table's own noise;
:func:`shuffled_cells` takes the cells' information away (its VoI must be about 0).

Layout: scores ``(C, K, E)``: C cells, K knob values, E paired episodes.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from cfdata.sim.actors import PretrainedActor
from cfdata.sim.ranges import ConfounderRange
from cftrain.common.knobs import HoldStill, KnobActor, is_actor
from cftrain.common.manipulation import CHECK_EPISODES, INERT, TorqueWatch
from cftrain.evaluation.protocols import ConfounderProtocol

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


def _choose_and_score(pick: np.ndarray, score: np.ndarray) -> np.ndarray:
    """Values chosen on ``pick`` (..., C, K) means, scored on ``score`` (..., C, K) means:
    per-cell choice minus the single best value, (...)."""
    per_cell = np.take_along_axis(score, pick.argmax(axis=-1)[..., None], axis=-1)[..., 0]
    single = np.take_along_axis(score, pick.mean(axis=-2).argmax(axis=-1)[..., None, None], -1)
    return per_cell.mean(axis=-1) - single[..., 0].mean(axis=-1)


def _halves(e: int, rng: np.random.Generator, cells: int, n: int) -> tuple[np.ndarray, np.ndarray]:
    """Per replicate and cell, a random split of the E episodes: indices (n, C, E // 2) and
    (n, C, E - E // 2)."""
    order = np.argsort(rng.random((n, cells, e)), axis=-1)
    return order[..., : e // 2], order[..., e // 2 :]


def _weighted(scores: np.ndarray, weights: np.ndarray) -> np.ndarray:
    """(n, C, K) means of ``scores`` (C, K, E) with ``weights`` (n, C, E), each (n, c) row
    summing to 1."""
    return np.matmul(weights.transpose(1, 0, 2), scores.transpose(0, 2, 1)).transpose(1, 0, 2)


def _means(scores: np.ndarray, idx: np.ndarray) -> np.ndarray:
    """(n, C, K) means of ``scores`` (C, K, E) over the episodes ``idx`` (n, C, m) of each
    cell (repeats counted)."""
    n, c, m = idx.shape
    e = scores.shape[2]
    rows = np.arange(n * c).reshape(n, c, 1) * e
    weights = np.bincount((rows + idx).ravel(), minlength=n * c * e).reshape(n, c, e) / m
    return _weighted(scores, weights)


def _both_ways(scores: np.ndarray, a: np.ndarray, b: np.ndarray) -> np.ndarray:
    ma = _means(scores, a)
    mb = _means(scores, b)
    return (_choose_and_score(ma, mb) + _choose_and_score(mb, ma)) / 2


def _episode_bootstrap(
    scores: np.ndarray, rng: np.random.Generator, resamples: int, splits: int, chunk: int = 100
) -> np.ndarray:
    """(resamples,) replicates of the cross-validated VoI: per replicate each cell's E episodes
    drawn with replacement (their K paired scores together), then the VoI averaged over
    ``splits`` random halvings of the cell's episodes, each episode with its count on one side
    only (so that no episode is both chosen on and scored on). The replicates of a chunk share
    their halvings (each chunk draws its own)."""
    c, _, e = scores.shape
    out = []
    for start in range(0, resamples, chunk):
        n = min(chunk, resamples - start)
        counts = rng.multinomial(e, np.full(e, 1 / e), size=(n, c))[:, None]  # (n, 1, C, E)
        order = np.argsort(rng.random((splits, c, e)), axis=-1)  # shared by the chunk
        side = np.zeros((1, splits, c, e), bool)
        np.put_along_axis(side, order[None, ..., : e // 2], True, axis=-1)
        values = []
        for half in (side, ~side):
            w = (counts + 1e-9) * half  # an empty half (never seen in practice) averages its own
            values.append(_weighted(scores, (w / w.sum(-1, keepdims=True)).reshape(-1, c, e)))
        both = (_choose_and_score(*values) + _choose_and_score(*values[::-1])) / 2
        out.append(both.reshape(n, splits).mean(axis=1))
    return np.concatenate(out)


def _halves_bootstrap(scores: np.ndarray, rng: np.random.Generator, resamples: int) -> np.ndarray:
    """The earlier replicates: one random halving per replicate, each half resampled with
    replacement on its own. Each replicate carries one halving's randomness, which the point
    estimate averages away, so the interval is about twice too wide."""
    c, _, e = scores.shape
    a, b = _halves(e, rng, c, resamples)
    a = np.take_along_axis(a, rng.integers(a.shape[-1], size=a.shape), axis=-1)
    b = np.take_along_axis(b, rng.integers(b.shape[-1], size=b.shape), axis=-1)
    return _both_ways(scores, a, b)


def cross_validated(
    scores: np.ndarray,
    seed: int = 0,
    splits: int = 200,
    resamples: int = 1000,
    interval: str = "episodes",
) -> dict:
    """The cross-validated VoI of ``scores`` (C, K, E) (the mean over ``splits`` halvings), its
    bootstrap 95% interval and the in-sample figure (biased upwards). The interval is the
    replicates' spread about their median placed on the point figure: a replicate draws each
    cell's episodes with replacement, and its duplicates make the choice on one half noisier, so
    the replicates sit below the figure (for a knob whose one value is best everywhere, the
    percentile interval can miss the figure altogether). ``interval``:
    ``"episodes"`` (:func:`_episode_bootstrap`, 20 halvings per replicate) or ``"halves"`` (the
    earlier, too wide, :func:`_halves_bootstrap`)."""
    scores = np.asarray(scores, np.float64)
    c, _, e = scores.shape
    if e < 4:
        raise ValueError("need at least 4 episodes per cell to cross-validate")
    rng = np.random.default_rng(seed)
    point = float(_both_ways(scores, *_halves(e, rng, c, splits)).mean())
    if interval == "episodes":
        reps = _episode_bootstrap(scores, rng, resamples, 20)
    elif interval == "halves":
        reps = _halves_bootstrap(scores, rng, 2 * resamples)
    else:
        raise ValueError(f"unknown interval {interval!r}: episodes or halves")
    means = scores.mean(axis=2)
    lo, mid, hi = np.percentile(reps, [2.5, 50, 97.5])
    return {
        "voi": point,
        "ci95": [point - float(mid - lo), point + float(hi - mid)],
        "in_sample": float(_choose_and_score(means, means)),
    }


def shuffled_cells(scores: np.ndarray, rng: np.random.Generator) -> np.ndarray:
    """``scores`` (C, K, E) with the cell labels shuffled: the C x E episodes, each with its K
    paired scores, dealt to the cells at random (E per cell). Knowing a shuffled cell is worth
    nothing, so its VoI is about 0."""
    c, k, e = scores.shape
    flat = np.moveaxis(scores, 1, 2).reshape(c * e, k)[rng.permutation(c * e)]
    return np.moveaxis(flat.reshape(c, e, k), 2, 1)


def monotone(best: np.ndarray) -> dict:
    """Whether the best value per cell, ``best`` (M, F) over the mass x friction grid, moves
    monotonically with mass (the same direction in every friction column) or with friction (in
    every mass row), and is not the same everywhere along it."""

    def along(x: np.ndarray) -> bool:
        d = np.diff(x, axis=0)
        return bool(d.any()) and bool((d >= 0).all() or (d <= 0).all())

    return {"mass": along(best), "friction": along(best.T)}


def changed_summary(values: list[float], changed: np.ndarray | None) -> dict:
    """The manipulation check of a knob from ``changed`` (C, K, E): each episode's changed
    fraction for every value (:mod:`cftrain.common.manipulation`; NaN where not measured, e.g. value
    1, the actor itself). Per value the median over every episode of every cell; the knob's
    ``changed_fraction`` is the largest of them over its values (its authority at its most)."""
    if changed is None:
        return {"changed_fraction": None, "changed_per_value": None}
    changed = np.asarray(changed, np.float64)
    per_value = [
        None if np.isnan(changed[:, k]).all() else float(np.nanmedian(changed[:, k]))
        for k in range(len(values))
    ]
    measured = [x for x in per_value if x is not None]
    return {
        "changed_fraction": max(measured) if measured else None,
        "changed_per_value": per_value,
    }


def verdict(has_value: bool, changed_fraction: float | None) -> str | None:
    """ "inert" (changed fraction below :data:`cftrain.common.manipulation.INERT`: nothing it could
    find was tested), else "has value" or "no value"; None when the check was not run."""

    if changed_fraction is None:
        return None
    if changed_fraction < INERT:
        return "inert"
    return "has value" if has_value else "no value"


def knob_voi(
    values: list[float],
    scores: np.ndarray,
    grid: Grid,
    seed: int = 0,
    changed: np.ndarray | None = None,
) -> dict:
    """One knob: per-cell means, the best value per cell, the single best value, the VoI with
    its interval, monotonicity, the manipulation check (:func:`changed_summary` of
    ``changed`` (C, K, E)) and the verdict."""
    means = scores.mean(axis=2)
    best = np.asarray(values)[means.argmax(axis=1)]  # ties: the first (a saturated cell)
    cv = cross_validated(scores, seed)
    mono = monotone(best.reshape(grid.shape))
    has_value = bool(
        cv["voi"] >= VALUE and cv["ci95"][0] > 0 and (mono["mass"] or mono["friction"])
    )
    check = changed_summary(values, changed)
    return {
        "values": list(values),
        "means": means.round(4).tolist(),
        "best_per_cell": best.tolist(),
        "best_single": float(values[int(means.mean(axis=0).argmax())]),
        **cv,
        "monotone": mono,
        "has_value": has_value,
        **check,
        "verdict": verdict(has_value, check["changed_fraction"]),
    }


def cell_actors(task: str, knobs: dict[str, list[float]], reference: bool = True) -> dict:
    """name -> policy of every knob value of one cell (the value that is the pretrained actor,
    :func:`cftrain.common.knobs.identity`, runs once as ``pretrained``), plus the floor
    ``hold`` and the actor when ``reference``."""

    base = PretrainedActor(task)
    actors: dict = {"hold": HoldStill(), "pretrained": base} if reference else {}
    for kind, values in knobs.items():
        for v in values:
            if not is_actor(kind, v):
                actors[f"{kind}={v:g}"] = KnobActor(base, kind, v)
    return actors


def actor_key(kind: str, value: float) -> str:
    return "pretrained" if is_actor(kind, value) else f"{kind}={value:g}"


def score_cell(
    task: str,
    protocol: ConfounderProtocol,
    seeds: list[int],
    knobs: dict[str, list[float]],
    horizon: int,
    reference: bool = True,
) -> dict:
    """Every actor of :func:`cell_actors` on the same seeded episodes of one cell: name ->
    full-integrated fractional success over ``horizon`` steps (E,); for every knob value, the
    changed fraction against the actor on its own states of each of the first
    :data:`cftrain.common.manipulation.CHECK_EPISODES` episodes, in a pass of its own
    (``changed``, :class:`cftrain.common.manipulation.TorqueWatch`); the confounders."""
    # gymnasium: imported where used, not at start-up
    from cftrain.evaluation.confounder_eval import EpisodeWorld, run_episode

    world = EpisodeWorld(protocol, task)
    actors = cell_actors(task, knobs, reference)
    for actor in actors.values():
        if isinstance(actor, KnobActor) and actor.needs_robot:
            actor.attach(world.env.unwrapped)
    out: dict = {name: [] for name in actors}
    changed: dict = {}
    confounders = []
    try:
        for s in seeds:
            for name, actor in actors.items():
                row = run_episode(world, actor, s, steps=horizon)
                out[name].append(row["full_integrated"])
            confounders.append(row["confounders"])
        for name, actor in actors.items():  # the check's own pass, on the first episodes
            if isinstance(actor, KnobActor):
                watch = TorqueWatch(actor, actor.base)
                for s in seeds[:CHECK_EPISODES]:
                    run_episode(world, watch, s, steps=horizon)
                changed[name] = watch.fractions()
    finally:
        world.close()
    return {"scores": out, "changed": changed, "confounders": confounders, "seeds": list(seeds)}


def residuals(scores: np.ndarray) -> np.ndarray:
    """``scores`` (C, K, E) minus each cell's and value's mean over episodes: the episode-level
    noise of a real table, paired across values."""
    scores = np.asarray(scores, np.float64)
    return scores - scores.mean(axis=2, keepdims=True)


def planted(residual: np.ndarray, voi: float, shape: tuple[int, int], rng) -> np.ndarray:
    """A table (C, K, E) with a known VoI ``voi``: the episodes of ``residual`` (C, K, E)
    resampled with replacement within each cell (their K paired scores kept together), plus a
    bonus for one value per cell. The grid ``shape`` (M, F) is mass-major; along its mass rows
    (its friction columns when it has one row) bin i of n favours value ``i (K - 1) / (n - 1)``
    by ``voi n / (n - 1)``: the best value moves monotonically, the single best value loses the
    bonus in n - 1 of n bins, so knowing the bin is worth ``voi``."""
    c, k, e = residual.shape
    m, f = shape
    along = np.repeat(np.arange(m), f) if m > 1 else np.tile(np.arange(f), m)
    n = m if m > 1 else f
    bonus = np.zeros((c, k))
    bonus[np.arange(c), np.round(along * (k - 1) / (n - 1)).astype(int)] = voi * n / (n - 1)
    idx = np.broadcast_to(rng.integers(e, size=(c, 1, e)), residual.shape)
    return bonus[:, :, None] + np.take_along_axis(residual, idx, axis=2)


def detection_rate(
    residual: np.ndarray, voi: float, grid: Grid, simulations: int = 100, seed: int = 0
) -> float:
    """How often :func:`knob_voi` says "has value" on :func:`planted` tables of true VoI
    ``voi`` built on ``residual`` (C, K, E)."""
    rng = np.random.default_rng(seed)
    values = list(range(residual.shape[1]))
    hits = 0
    for i in range(simulations):
        table = planted(residual, voi, grid.shape, rng)
        hits += knob_voi(values, table, grid, seed=seed + i)["has_value"]
    return hits / simulations
