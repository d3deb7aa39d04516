"""Triplets from several recordings as one set of arrays, and its train/val/held-out split."""

from __future__ import annotations

import json
from dataclasses import dataclass
from pathlib import Path

import numpy as np

from cfdata.base.errors import RecordingNotFoundError
from cfdata.data.layout import ObservationLayout
from cfdata.datasets import sources
from cfmodels import cache
from cfmodels.errors import DatasetError


def expand(patterns: list[str | Path]) -> list[Path]:
    """:func:`cfdata.datasets.sources.expand` (files, folders, manifests, globs, URIs), its
    refusal as a :class:`DatasetError`."""
    try:
        return sources.expand(patterns)
    except RecordingNotFoundError as exc:
        raise DatasetError(str(exc)) from None


@dataclass(frozen=True)
class TripletSet:
    """Shapes: ``ab`` (N, T, D), ``c`` (N, D), ``d`` (N, T-1, D) float32; ``confounders`` name ->
    (N, width). ``source[i]`` indexes ``files``. The confounder values are for evaluation
    only."""

    ab: np.ndarray
    c: np.ndarray
    d: np.ndarray
    confounders: dict[str, np.ndarray]
    source: np.ndarray
    triplet: np.ndarray
    files: tuple[str, ...]
    task: str
    mode: str
    factual: str
    layout: str

    def __len__(self) -> int:
        return len(self.ab)

    @property
    def horizon(self) -> int:
        return self.ab.shape[1]

    def subset(self, index: np.ndarray) -> TripletSet:
        return TripletSet(
            ab=self.ab[index],
            c=self.c[index],
            d=self.d[index],
            confounders={k: v[index] for k, v in self.confounders.items()},
            source=self.source[index],
            triplet=self.triplet[index],
            files=self.files,
            task=self.task,
            mode=self.mode,
            factual=self.factual,
            layout=self.layout,
        )

    def labels(self) -> dict[str, np.ndarray]:
        """Scalar confounder columns (N,) by name, ``name[i]`` for wider ones."""
        out = {}
        for name, v in self.confounders.items():
            if v.shape[1] == 1:
                out[name] = v[:, 0]
            else:
                out.update({f"{name}[{i}]": v[:, i] for i in range(v.shape[1])})
        return out


def _same(parts: list[cache.TripletArrays], key: str, what: str) -> str:
    values = {p.meta[key] for p in parts}
    if len(values) > 1:
        detail = ", ".join(f"{Path(p.meta['source']).name}: {p.meta[key][:40]}" for p in parts)
        raise DatasetError(f"recordings mix {what} ({detail}); fit on one kind at a time")
    return values.pop()


def _joined(parts: list[cache.TripletArrays], key: str) -> str:
    """One value, or ``a+b`` for recordings that differ in it (modes, factual starts)."""
    return "+".join(dict.fromkeys(p.meta[key] for p in parts))


def _layout_record(meta: dict[str, str]) -> str:
    """A cached recording's layout record in today's form (its blocks named)."""
    try:
        return json.dumps(ObservationLayout.from_json(json.loads(meta["layout"])).to_json())
    except (ValueError, TypeError, KeyError) as exc:
        raise DatasetError(f"{meta.get('source')}: its observation layout ({exc})") from None


def load(
    patterns: list[str | Path], cache_dir: Path | None = None, allow_incomplete: bool = False
) -> TripletSet:
    """Every triplet of the matching recordings, through the columnar cache (recordings whose
    writer did not finish only with ``allow_incomplete``)."""
    parts = [cache.load(f, cache_dir, allow_incomplete) for f in expand(patterns)]
    for p in parts:  # entries cached before layouts named their blocks hold pushing's as it was
        p.meta["layout"] = _layout_record(p.meta)
    task = _same(parts, "task", "tasks")
    layout = _same(parts, "layout", "observation layouts")
    _same(parts, "horizon", "horizons (--horizon)")
    names = set(parts[0].confounders)
    if any(set(p.confounders) != names for p in parts):
        raise DatasetError("recordings latch different confounders; fit on one kind at a time")
    return TripletSet(
        ab=np.concatenate([p.ab for p in parts]),
        c=np.concatenate([p.c for p in parts]),
        d=np.concatenate([p.d for p in parts]),
        confounders={n: np.concatenate([p.confounders[n] for p in parts]) for n in sorted(names)},
        source=np.concatenate([np.full(len(p), i) for i, p in enumerate(parts)]),
        triplet=np.concatenate([p.triplet for p in parts]),
        files=tuple(p.meta["source"] for p in parts),
        task=task,
        mode=_joined(parts, "mode"),
        factual=_joined(parts, "factual"),
        layout=layout,
    )


@dataclass(frozen=True)
class Split:
    """Index arrays into a TripletSet. ``heldout`` holds the highest values of ``holdout``."""

    train: np.ndarray
    val: np.ndarray
    heldout: np.ndarray
    holdout: str | None
    #: Groups the validation split was drawn by: triplets with bit-identical AB windows.
    groups: int = 0

    def describe(self) -> dict:
        """What ``metrics.json`` says of the split."""
        return {
            "split": "validation drawn by unique AB window; identical windows stay together",
            "ab_groups": self.groups,
        }


def ab_groups(ab: np.ndarray) -> np.ndarray:
    """Group id (N,) of each AB window (N, T, D): equal ids for bit-identical windows, numbered
    in order of first appearance.

    Example:
        >>> import numpy as np
        >>> from cfmodels.dataset import ab_groups
        >>> ab_groups(np.array([[[1.0]], [[2.0]], [[1.0]]], np.float32)).tolist()
        [0, 1, 0]
    """
    rows = np.ascontiguousarray(ab).reshape(len(ab), -1).view(np.uint8)
    _, first, inverse = np.unique(rows, axis=0, return_index=True, return_inverse=True)
    rank = np.empty(len(first), np.int64)
    rank[np.argsort(first, kind="stable")] = np.arange(len(first))
    return rank[inverse.ravel()]


def split(
    data: TripletSet, seed: int, val_fraction: float, holdout: str, holdout_fraction: float
) -> Split:
    """Hold out the ``holdout_fraction`` highest values of confounder ``holdout`` (``auto``: the
    first recorded, ``none``: no held-out set), then draw ``val_fraction`` of the rest at random
    by AB window: triplets whose AB windows are bit-identical (paper mode repeats one window per
    block of one mass) all go to the same side, so validation never holds copies of training
    windows.
    """
    n = len(data)
    labels = data.labels()
    if holdout == "auto":
        holdout = next(iter(labels), "none")
    heldout = np.zeros(0, dtype=np.int64)
    if holdout != "none" and holdout_fraction > 0:
        if holdout not in labels:
            known = ", ".join(labels) or "none recorded"
            raise DatasetError(f"cannot hold out {holdout!r}: confounders are {known}")
        count = int(round(holdout_fraction * n))
        heldout = np.sort(np.argsort(labels[holdout], kind="stable")[n - count :])
    rest = np.setdiff1d(np.arange(n), heldout)
    groups = ab_groups(data.ab[rest])
    n_groups = int(groups.max()) + 1 if len(rest) else 0
    n_val = max(1, int(round(val_fraction * len(rest))))
    # Whole groups in a seeded order until the validation share is reached (with unique
    # windows this is a plain random split).
    order = np.random.default_rng(seed).permutation(n_groups)
    sizes = np.bincount(groups, minlength=n_groups)[order]
    taken = order[: int(np.searchsorted(np.cumsum(sizes), n_val)) + 1]
    in_val = np.isin(groups, taken)
    if in_val.all() or n_groups < 2:
        raise DatasetError(
            f"{n} triplets ({n_groups} distinct AB windows) are too few to split into "
            "training and validation"
        )
    return Split(
        train=rest[~in_val],
        val=rest[in_val],
        heldout=heldout,
        holdout=holdout if len(heldout) else None,
        groups=n_groups,
    )
