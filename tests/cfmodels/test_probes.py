import numpy as np

from cfmodels.probes import ab_statistics, r2, ridge_r2, supervised_ceiling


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


def test_supervised_ceiling_learns_a_label_written_in_the_windows():
    rng = np.random.default_rng(1)
    label = rng.uniform(0, 1, size=240)
    ab = rng.normal(size=(240, 5, 4)).astype(np.float32) * 0.1
    ab[:, :, 2] += label[:, None]
    out = supervised_ceiling(ab[:200], {"m": label[:200]}, ab[200:], {"m": label[200:]}, seed=0)
    assert out["m"] > 0.8
    assert ab_statistics(ab).shape == (240, 12)
