"""The triplets of recordings as a ``torch.utils.data.Dataset``, over the memory-mapped cache.

Item ``i`` is ``(ab (T, D), c (D,), d (T-1, D))`` float32 tensors, in file and item order; with
``confounders=True`` a fourth element maps each latched confounder to its value, a float64
tensor (width,). Those values are PRIVILEGED: the simulator's truth, for probing and evaluation;
a model that is to be deployed must infer them from AB.

Example (``tests/cfmodels/test_torch_dataset.py`` runs it)::

    from torch.utils.data import DataLoader
    from cfmodels import TripletDataset

    ds = TripletDataset(["recordings/demo.manifest.json"])
    loader = DataLoader(ds, batch_size=64, shuffle=True, num_workers=2)
    for ab, c, d in loader:              # (B, T, D), (B, D), (B, T-1, D)
        ...
"""

from __future__ import annotations

import bisect
import operator
from pathlib import Path

import numpy as np
import torch
from torch.utils.data import Dataset

from cfmodels import cache
from cfmodels.dataset import expand


class TripletDataset(Dataset):
    """``paths``: files, folders, manifests, globs or URIs
    (:func:`cfdata.datasets.sources.expand`)."""

    def __init__(
        self,
        paths: list[str | Path] | str | Path,
        cache_dir: Path | None = None,
        allow_incomplete: bool = False,
        confounders: bool = False,
    ) -> None:
        paths = [paths] if isinstance(paths, str | Path) else list(paths)
        cache_dir = Path(cache_dir) if cache_dir is not None else None
        self.parts = [cache.load(f, cache_dir, allow_incomplete) for f in expand(paths)]
        self.files = [p.meta["source"] for p in self.parts]
        self.confounders = confounders
        self._ends = np.cumsum([len(p) for p in self.parts]).tolist()

    def __len__(self) -> int:
        return self._ends[-1] if self._ends else 0

    def __getitem__(self, index: int):
        index = operator.index(index)
        if index < 0:
            index += len(self)
        if not 0 <= index < len(self):
            raise IndexError(f"triplet {index} out of range: the dataset holds {len(self)}")
        k = bisect.bisect_right(self._ends, index)
        part = self.parts[k]
        i = index - (self._ends[k - 1] if k else 0)
        item = tuple(torch.from_numpy(np.array(a[i])) for a in (part.ab, part.c, part.d))
        if not self.confounders:
            return item
        privileged = {n: torch.from_numpy(np.array(v[i])) for n, v in part.confounders.items()}
        return (*item, privileged)
