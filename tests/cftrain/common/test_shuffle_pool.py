"""The shuffled control's fixed pool: built from the training distribution, saved, checked."""

import numpy as np
import pytest

from cfdata.base.errors import ConfigError
from cfdata.sim.ranges import parse_ranges
from cfmodels.rep import CausalRepresentation
from cftrain.common import shuffle_pool
from cftrain.common.config import TrainConfig


def test_a_pool_is_built_from_the_training_ranges_saved_and_read_back(cf_model, tmp_path):
    rep = CausalRepresentation.load(cf_model)
    cfg = TrainConfig(confounder_range=parse_ranges("block_mass=0.015:0.4")).validate()
    pool = shuffle_pool.build(cfg, rep, size=3)
    assert pool.shape == (3, rep.dim) and pool.dtype == np.float32
    assert len({tuple(u) for u in pool}) == 3  # three episodes, three confounder draws
    np.testing.assert_array_equal(shuffle_pool.build(cfg, rep, size=3), pool)  # seeded
    path = tmp_path / shuffle_pool.FILE
    np.save(path, pool)
    np.testing.assert_array_equal(shuffle_pool.load_or_build(tmp_path, cfg, rep), pool)


@pytest.mark.parametrize(
    "content",
    [
        np.array([{"a": 1}], dtype=object),
        np.zeros((3, 2)),
        np.full((3, 4), np.nan),
        np.zeros((0, 4)),
    ],
)
def test_a_bad_pool_file_is_refused_in_one_line(content, tmp_path):
    path = tmp_path / "pool.npy"
    np.save(path, content, allow_pickle=True)
    with pytest.raises(ConfigError, match="shuffle pool"):
        shuffle_pool.load(path, 4)
