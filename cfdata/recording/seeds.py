"""The seed of each item of a recording: derived from the run seed and the item index alone, so
the data does not depend on how items are split across workers."""

from __future__ import annotations

import numpy as np


def item_seed(seed: int, index: int, *key: int) -> int:
    """A 63-bit seed for item ``index`` of a run seeded with ``seed``."""
    ss = np.random.SeedSequence(entropy=seed, spawn_key=(index, *key))
    return int(ss.generate_state(1, np.uint64)[0] >> np.uint64(1))
