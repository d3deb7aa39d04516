import numpy as np
import torch

from cfdata.data.layout import LAYOUT
from cfmodels.config import DEFAULT
from cfmodels.model import CFModel
from cfmodels.normaliser import Normaliser
from cfmodels.probes import ab_statistics, r2, ridge_r2, supervised_baseline


def test_ridge_recovers_a_linear_label_and_not_noise():
    rng = np.random.default_rng(0)
    x = rng.normal(size=(200, 6))
    y = x @ np.array([1.0, -2.0, 0, 0, 0.5, 0]) + 0.01 * rng.normal(size=200)
    assert ridge_r2(x[:150], y[:150], x[150:], y[150:]) > 0.99
    noise = rng.normal(size=200)
    assert ridge_r2(x[:150], noise[:150], x[150:], noise[150:]) < 0.1


def test_r2_of_the_mean_is_zero_and_of_the_truth_is_one():
    y = np.array([1.0, 2.0, 3.0, 4.0])
    assert r2(y, y) == 1.0
    assert r2(np.full(4, y.mean()), y) == 0.0


def test_supervised_baseline_learns_a_label_written_in_the_windows():
    rng = np.random.default_rng(1)
    label = rng.uniform(0, 1, size=240)
    ab = rng.normal(size=(240, 5, LAYOUT.dim)).astype(np.float32) * 0.1
    ab[:, :, LAYOUT.slice("tool_block.cartesian_position")] += label[:, None, None]
    torch.manual_seed(0)
    model = CFModel(DEFAULT.model, Normaliser.fit(ab[:200], ab[:200, 0], ab[:200, 1:]))
    out = supervised_baseline(
        model,
        DEFAULT.model.hidden,
        ab[:200],
        {"m": label[:200]},
        ab[200:],
        {"m": label[200:]},
        seed=0,
        epochs=20,
    )
    assert out["m"] > 0.8
    assert ab_statistics(ab).shape == (240, 3 * LAYOUT.dim)
