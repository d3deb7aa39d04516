import numpy as np
import pytest
import torch

from cfmodels import dataset
from cfmodels.config import DEFAULT
from cfmodels.fitting import build
from cfmodels.metrics import prediction_metrics
from cfmodels.normaliser import moving_dims


def test_moving_dims_are_those_that_change_within_a_window():
    w = np.zeros((3, 4, 5), np.float32)
    w[1, 2, 0] = 1.0  # changes within one window
    w[:, :, 3] = np.arange(3)[:, None]  # differs between windows, constant within each
    assert moving_dims(w).tolist() == [True, False, False, False, False]


def test_a_model_that_predicts_nothing_scores_exactly_copy_c(fit_file):
    data = dataset.load([fit_file])
    model, _ = build(DEFAULT, data)
    with torch.no_grad():
        model.delta.weight.zero_()
        model.delta.bias.zero_()
    m = prediction_metrics(model, data, seed=0)
    assert m["val_mse"] == pytest.approx(m["copy_c_mse"], rel=1e-6)
    assert m["val_mse_moving"] == pytest.approx(m["copy_c_mse_moving"], rel=1e-6)
    assert m["u_shuffled_mse_moving_z"] == pytest.approx(m["copy_c_mse_moving_z"], rel=1e-6)
    assert m["copy_c_mse_moving"] > m["copy_c_mse"] > 0  # constant dims dilute the full mean
    assert "tool_block.cartesian_position[0]" in m["moving_dims"]
    assert "goal_block.size[0]" not in m["moving_dims"]
    assert len(m["per_dim_mse"]) == 56
