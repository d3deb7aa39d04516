"""``oracle``: the true confounder values of the episode, normalised to [-1, 1] over their ranges
(PRIVILEGED: the upper bound, what knowing them is worth). At evaluation they are read from
pybullet at each episode start."""

from __future__ import annotations

import numpy as np

from cfdata.base.errors import ConfigError
from cfdata.data.targets import Target, labelled
from cfdata.data.tasks import task_spec
from cfdata.sim.ranges import ConfounderRange
from cftrain.common.episode_reps import Encoder
from cftrain.common.representations.base import Representation


class OracleRep:
    """The episode's true confounder values (``info["confounders"]``), normalised over the
    training ``ranges`` and clipped to [-1, 1]: one value per range, a block mass range one per
    block (stacking2: 2), (width,). PRIVILEGED.

    A value outside the training ranges is shown as the nearest end of its range, never as an
    input the agent never saw; ``clipped`` counts the episodes where that happened.
    """

    privileged = True

    def __init__(self, ranges: tuple[ConfounderRange, ...], objects: int = 1) -> None:
        self.ranges = ranges
        #: values per range: a block mass range has one per block (stacking2: 2)
        self.counts = [objects if r.target is Target.BLOCK_MASS else 1 for r in ranges]
        self.width = sum(self.counts)
        self.current = np.zeros(self.width, np.float32)
        self.clipped = 0

    def set_encoder(self, encoder: Encoder) -> None:
        """Nothing: the oracle encodes no observation."""

    def reset(self, obs: np.ndarray, info: dict) -> np.ndarray:
        values = info["confounders"]
        raw = []
        for r, n in zip(self.ranges, self.counts, strict=True):
            got = labelled(values, r.target)
            if len(got) != n:
                raise ConfigError(f"the oracle reads {n} values of {r.target}, got {len(got)}")
            raw += [r.normalise(v[0]) for v in got]
        raw = np.array(raw)
        self.current = np.clip(raw, -1.0, 1.0).astype(np.float32)
        self.clipped += bool((np.abs(raw) > 1.0 + 1e-9).any())
        return self.current

    def step(self, obs: np.ndarray, info: dict) -> np.ndarray:
        return self.current


class Oracle(Representation):
    name = "oracle"
    needs_cf_model = False
    privileged = True
    needs_confounder_range = True

    def episode_rep(self, cfg, rep, seed, pool) -> OracleRep:
        return OracleRep(cfg.confounder_range, task_spec(cfg.task).layout.objects)


ARM = Oracle()
