"""cfmodels.TripletDataset: the triplets as torch tensors, through a DataLoader with workers."""

import numpy as np
import pytest
import torch
from torch.utils.data import DataLoader

import cfdata
import cfmodels
from cfdata.base.errors import ItemNotFoundError


def test_the_module_docstring_example_runs(cf_file, tmp_path):
    ds = cfmodels.TripletDataset([cf_file], cache_dir=tmp_path / "cache")
    loader = DataLoader(ds, batch_size=2, shuffle=True, num_workers=2)
    seen = 0
    for ab, c, d in loader:  # (B, T, D), (B, D), (B, T-1, D)
        assert ab.dtype == torch.float32 and ab.shape[1:] == (8, cfdata.LAYOUT.dim)
        assert c.shape[1:] == (cfdata.LAYOUT.dim,) and d.shape[1:] == (7, cfdata.LAYOUT.dim)
        seen += len(ab)
    assert seen == len(ds) == 3


def test_items_equal_the_recordings_triplets_and_labels_only_when_asked(cf_file, tmp_path):
    ds = cfmodels.TripletDataset(cf_file, cache_dir=tmp_path / "cache")
    triplets = list(cfdata.open_recording(cf_file).triplets())
    for item, t in zip(ds, triplets, strict=True):
        assert len(item) == 3
        for got, want in zip(item, (t.ab, t.c, t.d), strict=True):
            np.testing.assert_array_equal(got.numpy(), want)
    labelled = cfmodels.TripletDataset(cf_file, cache_dir=tmp_path / "cache", confounders=True)
    *_, privileged = labelled[-1]
    assert set(privileged) == set(triplets[-1].confounders)
    for name, value in privileged.items():
        np.testing.assert_allclose(value.numpy(), triplets[-1].confounders[name])
    with pytest.raises(IndexError, match="out of range"):
        ds[3]


def test_open_dataset_is_one_object_with_len_indexing_and_clear_errors(cf_file, plain_file):
    ds = cfdata.open_dataset(cf_file.parent / "cf*.mcap")  # a glob, as a folder or manifest
    assert isinstance(ds, cfdata.Dataset) and ds.items == "triplets"
    assert len(ds) == ds.num_triplets == 3 and len(list(ds.triplets())) == 3
    assert ds.triplet(-1).index == list(ds.triplets())[-1].index
    assert ds.episode(0).episode == next(ds.episodes()).episode
    with pytest.raises(ItemNotFoundError, match="no triplet 99: the dataset holds 3"):
        ds.triplet(99)
    with pytest.raises(ItemNotFoundError, match="has no complete episode 999"):
        ds.recordings[0].episode(999)
    plain = cfdata.open_dataset(plain_file)
    assert plain.items == "episodes" and len(plain) == plain.num_episodes > 0
    assert plain[0].episode == next(plain.episodes()).episode


def test_dir_lists_the_public_names():
    assert {"open_dataset", "Dataset", "record", "RecordConfig", "Policy"} <= set(dir(cfdata))
    assert {"TripletDataset", "fit", "CausalRepresentation"} <= set(dir(cfmodels))


def test_numpy_integers_index_and_a_cache_folder_may_be_a_string(cf_file, tmp_path):
    ds = cfmodels.TripletDataset(cf_file, cache_dir=str(tmp_path / "cache"))
    np.testing.assert_array_equal(ds[np.int64(1)][0].numpy(), ds[1][0].numpy())
    data = cfdata.open_dataset(cf_file)
    assert data.triplet(np.int64(1)).index == data.triplet(1).index
