"""The fit trusts nothing it has not checked: cache entries, incomplete recordings, its loss."""

import numpy as np
import pyarrow as pa
import pytest

from cfmodels import cache
from cfmodels.config import preset
from cfmodels.errors import DatasetError, FitError
from cfmodels.fitting import fit


def test_a_bit_flipped_cache_entry_is_rebuilt(fit_file, tmp_path):
    first = cache.load(fit_file, tmp_path)
    (entry,) = tmp_path.glob("*.arrow")
    data = bytearray(entry.read_bytes())
    data[len(data) // 2] ^= 0x40  # inside the column buffers
    entry.write_bytes(bytes(data))
    again = cache.load(fit_file, tmp_path)
    assert not again.cache_hit
    np.testing.assert_array_equal(again.ab, first.ab)


def test_an_entry_made_for_another_recording_is_not_used(fit_file, cf_file, tmp_path):
    other = cache.load(cf_file, tmp_path)
    (other_entry,) = tmp_path.glob("*.arrow")
    key = cache.content_key(fit_file)
    other_entry.rename(tmp_path / f"{key}.arrow")  # a valid entry under the wrong name
    got = cache.load(fit_file, tmp_path)
    assert not got.cache_hit and len(got) == 12 != len(other)


def test_incomplete_recordings_are_refused_unless_asked(fit_file, tmp_path):
    partial = tmp_path / "x.mcap.partial"
    partial.write_bytes(fit_file.read_bytes())
    with pytest.raises(DatasetError, match="incomplete.*12 complete triplets.*--allow-incomplete"):
        cache.load(partial, tmp_path / "c")
    assert len(cache.load(partial, tmp_path / "c", allow_incomplete=True)) == 12


def test_a_fit_whose_loss_turns_nan_stops_with_an_error(fit_file, tmp_path):
    cfg = preset("default", epochs=2, batch_size=4, val_fraction=0.25, holdout="none", lr=1e30)
    with pytest.raises(FitError, match="the loss became"):
        fit([fit_file], cfg, tmp_path / "m")
    assert not (tmp_path / "m/model.pt").exists()


def test_the_entry_metadata_names_its_recording(fit_file, tmp_path):
    cache.load(fit_file, tmp_path)
    (entry,) = tmp_path.glob("*.arrow")
    meta = pa.ipc.open_file(pa.memory_map(str(entry))).schema.metadata
    assert meta[b"recording_key"].decode() == cache.content_key(fit_file)
    assert meta[b"rows"] == b"12" and meta[b"complete"] == b"true"
