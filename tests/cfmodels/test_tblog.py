from dataclasses import replace

import numpy as np
from tensorboard.backend.event_processing.event_accumulator import EventAccumulator

from cfmodels.config import preset
from cfmodels.fitting import fit

TINY_FIT = dict(epochs=1, batch_size=4, val_fraction=0.25, holdout_fraction=0.25)


def _scalars(folder) -> dict[str, list[tuple[int, float]]]:
    acc = EventAccumulator(str(folder)).Reload()
    return {tag: [(e.step, e.value) for e in acc.Scalars(tag)] for tag in acc.Tags()["scalars"]}


def test_a_resumed_fit_continues_its_curves_once_per_epoch(fit_file, tmp_path):
    cfg = preset("default", **TINY_FIT)
    fit([fit_file], cfg, tmp_path / "m", tensorboard=True)
    result = fit([fit_file], replace(cfg, epochs=3), tmp_path / "m", resume=True, tensorboard=True)
    got = _scalars(tmp_path / "m/tensorboard")
    history = result.metrics["history"]
    assert [s for s, _ in got["train/loss"]] == [1, 2, 3]
    for split in ("train", "val"):
        for term in history[0][split]:
            want = [float(np.float32(h[split][term])) for h in history]  # stored as float32
            assert [v for _, v in got[f"{split}/{term}"]] == want
    assert len(got["time/epoch_seconds"]) == 3


def test_no_tensorboard_folder_without_the_option(fit_file, tmp_path):
    fit([fit_file], preset("default", **TINY_FIT), tmp_path / "m")
    assert not (tmp_path / "m/tensorboard").exists()
