import numpy as np
import pytest

from cfmodels import dataset
from cfmodels.errors import DatasetError


def test_globs_folders_and_files_expand(fit_file, canonical_file):
    folder = fit_file.parent
    assert fit_file in dataset.expand([str(folder / "fit*.mcap")])
    assert {fit_file, canonical_file} <= set(dataset.expand([folder]))
    assert dataset.expand([fit_file, fit_file]) == [fit_file]
    with pytest.raises(DatasetError, match="no recordings match"):
        dataset.expand([str(folder / "nothing*.mcap")])


def test_files_are_concatenated(fit_file, cf_file):
    with pytest.raises(DatasetError, match="horizons"):
        dataset.load([fit_file, cf_file])
    data = dataset.load([fit_file, fit_file.parent / "canonical.mcap"])
    assert len(data) == 16 and data.files[0] == str(fit_file)
    assert list(np.bincount(data.source)) == [12, 4]
    assert data.factual == "sampled+canonical"


def test_mixed_tasks_are_refused(fit_file, picking_file):
    with pytest.raises(DatasetError, match="mix tasks"):
        dataset.load([fit_file, picking_file])


def test_split_is_disjoint_seeded_and_holds_out_the_heaviest(fit_file):
    data = dataset.load([fit_file])
    sp = dataset.split(data, seed=0, val_fraction=0.25, holdout="block_mass", holdout_fraction=0.25)
    parts = [sp.train, sp.val, sp.heldout]
    assert sorted(np.concatenate(parts)) == list(range(12))
    assert [len(p) for p in parts] == [7, 2, 3]
    mass = data.labels()["block_mass"]
    assert mass[sp.heldout].min() > mass[np.concatenate([sp.train, sp.val])].max()
    again = dataset.split(data, 0, 0.25, "block_mass", 0.25)
    other = dataset.split(data, 1, 0.25, "block_mass", 0.25)
    assert np.array_equal(again.val, sp.val) and not np.array_equal(other.val, sp.val)
    assert dataset.split(data, 0, 0.25, "auto", 0.25).holdout == "block_mass"
    assert len(dataset.split(data, 0, 0.25, "none", 0.25).heldout) == 0
    with pytest.raises(DatasetError, match="cannot hold out"):
        dataset.split(data, 0, 0.25, "block_size", 0.25)


def test_paper_windows_never_straddle_the_split(tmp_path):
    """Paper mode repeats one AB window per block of one mass: the split keeps each window's
    copies on one side."""
    from tests.helpers import make

    path = make(tmp_path, "paper-split", mode="paper", count=8, horizon=5, paper_epoch=4)
    data = dataset.load([path])
    groups = dataset.ab_groups(data.ab)
    assert len(set(groups.tolist())) == 2  # two blocks of four identical windows
    for seed in range(4):
        sp = dataset.split(data, seed, 0.25, "none", 0.0)
        assert sp.groups == 2 and len(sp.val) == 4 and len(sp.train) == 4
        assert not set(groups[sp.val].tolist()) & set(groups[sp.train].tolist())
        assert "unique AB window" in sp.describe()["split"]


def test_unique_windows_split_as_a_plain_random_split(fit_file):
    data = dataset.load([fit_file])
    sp = dataset.split(data, 3, 0.25, "none", 0.0)
    expected = np.random.default_rng(3).permutation(len(data))[:3]
    assert sp.groups == len(data)
    assert sp.val.tolist() == sorted(expected.tolist())
