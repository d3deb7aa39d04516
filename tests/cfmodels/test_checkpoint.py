import json

import numpy as np
import pytest
import torch

from cfdata.data.layout import LAYOUT
from cfmodels import checkpoint, dataset, predict
from cfmodels.config import preset
from cfmodels.errors import CheckpointError
from cfmodels.fitting import fit
from cfmodels.rep import CausalRepresentation


@pytest.fixture(scope="module")
def model_dir(fit_file, tmp_path_factory):
    out = tmp_path_factory.mktemp("model")
    cfg = preset("default", epochs=2, batch_size=4, val_fraction=0.25, holdout_fraction=0.25)
    fit([fit_file], cfg, out)
    return out


def test_round_trip_gives_the_same_predictions(model_dir, fit_file):
    data = dataset.load([fit_file])
    a = checkpoint.load_model(model_dir).model
    b = checkpoint.load_model(model_dir / checkpoint.MODEL_FILE).model
    u = predict.infer_u(a, data.ab)
    assert np.array_equal(u, predict.infer_u(b, data.ab))
    assert np.array_equal(predict.rollout(a, data.c, u, 5), predict.rollout(b, data.c, u, 5))


def test_representation_of_one_window_and_of_many(model_dir, fit_file):
    rep = CausalRepresentation.load(model_dir)
    data = dataset.load([fit_file])
    many = rep.infer(data.ab)
    assert many.shape == (12, rep.dim) and rep.horizon == 6
    assert np.allclose(rep.infer(data.ab[3]), many[3], atol=1e-6)
    assert rep.constant.shape == (rep.dim,)
    with pytest.raises(CheckpointError, match="AB window"):
        rep.infer(np.zeros((6, 10)))


def test_corrupt_missing_and_foreign_checkpoints_are_refused(model_dir, tmp_path):
    with pytest.raises(CheckpointError, match="no such"):
        checkpoint.load_model(tmp_path / "absent")
    bad = tmp_path / "bad.pt"
    bad.write_bytes((model_dir / checkpoint.MODEL_FILE).read_bytes()[:500])
    with pytest.raises(CheckpointError, match="corrupt"):
        checkpoint.load_model(bad)
    other = tmp_path / "other.pt"
    torch.save({"weights": torch.zeros(3)}, other)
    with pytest.raises(CheckpointError, match="not a cfmodels checkpoint"):
        checkpoint.load_model(other)


def test_a_checkpoint_whose_layout_is_damaged_or_not_its_weights_is_refused(model_dir, tmp_path):
    from cfdata.data.task_layouts import layout_for

    obj = checkpoint.read(model_dir / checkpoint.MODEL_FILE)
    layout = LAYOUT.to_json()
    obj["layout"] = json.dumps({**layout, "dim": 73})
    torch.save(obj, tmp_path / "model.pt")
    with pytest.raises(CheckpointError, match="does not match the model"):
        checkpoint.load_model(tmp_path)
    # a layout that reads but is not the one the weights were trained on (84 values, not 56)
    obj["layout"] = json.dumps(layout_for("stacking2").to_json())
    torch.save(obj, tmp_path / "model.pt")
    with pytest.raises(CheckpointError, match="does not match the model"):
        checkpoint.load_model(tmp_path)
