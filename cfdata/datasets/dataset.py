"""A dataset: the recordings a file, glob, folder, manifest or URI names, read as one.

Its items are its triplets, in recording and item order, when it holds any (counterfactual and
paper recordings), else its episodes (plain recordings): ``len(ds)``, ``ds[i]`` and iteration
follow the items; ``episodes()``/``episode(i)`` and ``triplets()``/``triplet(i)`` name their kind.
Episode ``i`` and triplet ``i`` count across the recordings (the shards of a manifest in item
order). ``recordings`` holds the :class:`~cfdata.format.reader.Recording` of each file.

Example:
    >>> from cfdata.datasets.dataset import Dataset
    >>> ds = Dataset([])
    >>> len(ds), ds.num_episodes, ds.num_triplets
    (0, 0, 0)
"""

from __future__ import annotations

import bisect
import operator
from collections.abc import Iterator
from functools import cached_property

from cfdata.base.errors import ItemNotFoundError
from cfdata.data.records import Episode, Triplet
from cfdata.format.reader import Recording


class Dataset:
    def __init__(self, recordings: list[Recording]) -> None:
        self.recordings = list(recordings)

    def __repr__(self) -> str:
        return (
            f"Dataset({len(self.recordings)} recordings, {self.num_episodes} episodes, "
            f"{self.num_triplets} triplets)"
        )

    # -- counts ---------------------------------------------------------------------------
    @cached_property
    def _episode_ids(self) -> list[list[int]]:
        return [[e.episode for e in r.episodes()] for r in self.recordings]

    @cached_property
    def _links(self) -> list[list]:
        return [r.complete_links() for r in self.recordings]

    @cached_property
    def _triplet_counts(self) -> list[int]:
        return [len(links) for links in self._links]

    @property
    def num_episodes(self) -> int:
        return sum(map(len, self._episode_ids))

    @property
    def num_triplets(self) -> int:
        return sum(self._triplet_counts)

    @property
    def items(self) -> str:
        """``"triplets"`` or ``"episodes"``: what ``len`` and indexing count."""
        return "triplets" if self.num_triplets else "episodes"

    def __len__(self) -> int:
        return self.num_triplets if self.items == "triplets" else self.num_episodes

    def __getitem__(self, index: int) -> Triplet | Episode:
        return self.triplet(index) if self.items == "triplets" else self.episode(index)

    def __iter__(self) -> Iterator[Triplet | Episode]:
        return self.triplets() if self.items == "triplets" else self.episodes()

    # -- access ---------------------------------------------------------------------------
    def episodes(self) -> Iterator[Episode]:
        for r in self.recordings:
            yield from r.episodes()

    def triplets(self) -> Iterator[Triplet]:
        for r in self.recordings:
            yield from r.triplets()

    def _locate(self, index: int, counts: list[int], what: str) -> tuple[int, int]:
        total = sum(counts)
        if isinstance(index, bool):
            raise TypeError(f"{what} indices are integers, got bool")
        index = operator.index(index)  # ints and numpy integers
        if index < 0:
            index += total
        if not 0 <= index < total:
            held = f"0-{total - 1}" if total else "none"
            raise ItemNotFoundError(f"no {what} {index}: the dataset holds {total} ({held})")
        ends = [sum(counts[: k + 1]) for k in range(len(counts))]
        k = bisect.bisect_right(ends, index)
        return k, index - (ends[k - 1] if k else 0)

    def episode(self, index: int) -> Episode:
        """Episode ``index`` of the whole dataset (negative counts from the end)."""
        k, i = self._locate(index, list(map(len, self._episode_ids)), "episode")
        return self.recordings[k].episode(self._episode_ids[k][i])

    def triplet(self, index: int) -> Triplet:
        """Triplet ``index`` of the whole dataset (negative counts from the end)."""
        k, i = self._locate(index, self._triplet_counts, "triplet")
        return self.recordings[k].triplet_of(self._links[k][i])
