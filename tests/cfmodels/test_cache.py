import shutil

import numpy as np
import pytest

from cfdata.format.reader import open_recording
from cfmodels import cache
from cfmodels.errors import DatasetError
from tests.helpers import make


def test_arrays_equal_the_readers_triplets(fit_file, tmp_path):
    arrays = cache.load(fit_file, tmp_path)
    triplets = list(open_recording(fit_file).triplets())
    assert len(arrays) == len(triplets) == 12
    assert arrays.ab.shape == (12, 6, 56) and arrays.d.shape == (12, 5, 56)
    for i, t in enumerate(triplets):
        assert np.array_equal(arrays.ab[i], t.ab)
        assert np.array_equal(arrays.c[i], t.c)
        assert np.array_equal(arrays.d[i], t.d)
        assert arrays.confounders["block_mass"][i, 0] == t.confounders["block_mass"][0]
    assert arrays.target == ["goal_pose"] * 12
    assert arrays.meta["task"] == "pushing" and arrays.meta["factual"] == "sampled"


def test_second_load_is_a_memory_mapped_hit(fit_file, tmp_path):
    first = cache.load(fit_file, tmp_path)
    second = cache.load(fit_file, tmp_path)
    assert not first.cache_hit and second.cache_hit
    assert len(list(tmp_path.glob("*.arrow"))) == 1
    assert not second.ab.flags.writeable  # a view of the mapped file, not a decoded copy
    assert np.array_equal(first.ab, second.ab)


def test_a_changed_file_gets_a_new_entry(fit_file, tmp_path):
    path = tmp_path / "rec.mcap"
    shutil.copy(fit_file, path)
    cache_dir = tmp_path / "cache"
    before = cache.load(path, cache_dir)
    shutil.copy(make(tmp_path, "other", count=2, horizon=6, seed=99), path)  # other content
    after = cache.load(path, cache_dir)
    assert not after.cache_hit and len(after) == 2 and len(before) == 12
    assert len(list(cache_dir.glob("*.arrow"))) == 2


def test_a_damaged_entry_is_rebuilt(fit_file, tmp_path):
    cache.load(fit_file, tmp_path)
    (entry,) = tmp_path.glob("*.arrow")
    entry.write_bytes(b"garbage")
    again = cache.load(fit_file, tmp_path)
    assert len(again) == 12 and not again.cache_hit


def test_a_plain_recording_has_no_triplets(plain_file, tmp_path):
    with pytest.raises(DatasetError, match="no triplets"):
        cache.load(plain_file, tmp_path)
    assert not list(tmp_path.glob("*.arrow"))
