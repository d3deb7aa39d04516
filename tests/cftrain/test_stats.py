"""Bootstrap intervals over seeds and paired episodes."""

import numpy as np
import pytest

from cftrain.stats import bootstrap_ci, paired_difference, summary


def test_the_interval_holds_the_mean_and_narrows_with_more_episodes():
    rng = np.random.default_rng(0)
    small, large = rng.uniform(size=(3, 10)), rng.uniform(size=(3, 1000))
    for table in (small, large):
        lo, hi = bootstrap_ci(table)
        assert lo <= table.mean() <= hi
    assert np.diff(bootstrap_ci(large)) < np.diff(bootstrap_ci(small))
    assert bootstrap_ci(small, seed=1) == bootstrap_ci(small, seed=1)


def test_a_constant_table_has_a_zero_width_interval():
    s = summary(np.full((3, 5), 0.4))
    assert s["mean"] == pytest.approx(0.4) and s["ci95"] == pytest.approx([0.4, 0.4])
    assert (s["seeds"], s["episodes"]) == (3, 5)


def test_paired_differences_see_a_shift_that_unpaired_noise_would_hide():
    rng = np.random.default_rng(1)
    episode_difficulty = rng.uniform(0, 1, size=(3, 40))  # shared by both arms: paired
    a, b = episode_difficulty + 0.05, episode_difficulty
    d = paired_difference(a, b)
    assert d["mean"] == pytest.approx(0.05) and d["excludes_zero"]
    assert not paired_difference(b, b)["excludes_zero"]
    with pytest.raises(ValueError, match="paired"):
        paired_difference(a, b[:, :10])


def test_a_single_value_has_no_interval():
    s = summary(np.array([[0.7]]))
    assert s["mean"] == 0.7 and s["ci95"] is None
    assert not paired_difference(np.array([[0.7]]), np.array([[0.5]]))["excludes_zero"]
