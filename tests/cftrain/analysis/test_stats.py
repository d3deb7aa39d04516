"""Intervals over seeds and paired episodes, in a crossed design: the two-way random-effects
interval every table uses, and the crossed bootstrap beside it."""

import numpy as np
import pytest

from cftrain.analysis.stats import (
    MIN_EPISODES_FOR_STARS,
    bootstrap_ci,
    coverage,
    difference,
    holm,
    summary,
    t_interval,
    two_way_difference,
    two_way_interval,
    welch_interval,
)

#: (seeds, episodes, seed SD) of the regimes the interval must hold in; episode SD 0.25, noise
#: 0.05, as in the experiments' tables.
REGIMES = [(3, 20, 0.03), (3, 20, 0.1), (3, 20, 0.2), (5, 100, 0.1)]


@pytest.mark.parametrize(("seeds", "episodes", "seed_sd"), REGIMES)
def test_every_table_s_interval_covers_the_true_mean_in_every_regime(seeds, episodes, seed_sd):
    """2,000 seeded synthetic tables per regime (a coverage of 0.95 reads 0.93-0.97 at 4 SE);
    ``summary(table)["ci95"]`` is this interval."""
    cover = coverage(two_way_interval, seeds, episodes, seed_sd, 0.25, 0.05, tables=2000)
    assert 0.90 <= cover <= 0.99
    table = np.random.default_rng(0).normal(size=(seeds, episodes))
    assert summary(table)["ci95"] == list(two_way_interval(table))


def test_the_crossed_bootstrap_undercovers_when_the_seed_effect_is_large():
    """Why the tables no longer use it: 3 x 20, seed SD 0.2 (the two-way interval: 0.93)."""
    boot = coverage(lambda y: bootstrap_ci(y, resamples=500), 3, 20, 0.2, 0.25, 0.05, tables=300)
    assert boot < 0.88
    assert coverage(two_way_interval, 3, 20, 0.2, 0.25, 0.05, tables=300) > boot + 0.05


def _within_seed_bootstrap(y, n=1000):
    """The earlier interval: episodes resampled independently within each seed."""
    rng = np.random.default_rng(0)
    s, e = y.shape
    seeds, episodes = rng.integers(s, size=(n, s)), rng.integers(e, size=(n, s, e))
    return np.percentile(y[seeds[..., None], episodes].mean(axis=(1, 2)), [2.5, 97.5])


def test_the_crossed_bootstrap_covers_the_true_mean_about_95_percent_of_the_time():
    """3 seeds x 20 shared episodes with a strong episode effect, as in the experiment."""
    crossed = coverage(lambda y: bootstrap_ci(y, resamples=1000))
    assert 0.90 <= crossed <= 0.99
    assert coverage(_within_seed_bootstrap) < 0.85  # what the shared episodes break


def test_a_difference_of_crossed_tables_covers_the_true_difference():
    def method(y):  # two arms, the same episodes, independent seeds; true difference 0
        rng = np.random.default_rng(int(abs(y[0, 0]) * 1e6))
        other = y.mean(axis=0) + rng.normal(0, 0.05, y.shape) + rng.normal(0, 0.03, (3, 1))
        return difference(y, other, resamples=1000)["ci95"]

    assert 0.90 <= coverage(method, tables=200) <= 1.0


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
    assert s["t95"] == pytest.approx([0.4, 0.4])
    assert (s["seeds"], s["episodes"]) == (3, 5)


def test_the_t_interval_is_over_seed_means():
    table = np.array([[0.1, 0.3], [0.5, 0.7], [0.3, 0.5]])  # seed means 0.2, 0.6, 0.4
    lo, hi = t_interval(table)
    half = 4.302652729911275 * 0.2 / np.sqrt(3)  # t(0.975, 2) * sd / sqrt(3)
    assert (lo, hi) == pytest.approx((0.4 - half, 0.4 + half))
    assert t_interval(table[:1]) is None
    assert welch_interval(np.array([0.2, 0.6, 0.4]), np.array([0.1])) == pytest.approx(
        (0.3 - half, 0.3 + half)
    )


def test_paired_differences_see_a_shift_that_unpaired_noise_would_hide():
    rng = np.random.default_rng(1)
    episode_difficulty = rng.uniform(0, 1, size=(1, 40)) + rng.normal(0, 0.01, (3, 40))
    a, b = episode_difficulty + 0.05, episode_difficulty
    d = difference(a, b)
    assert d["mean"] == pytest.approx(0.05) and d["excludes_zero"] and d["p"] < 0.01
    assert not difference(b, b)["excludes_zero"]


def test_a_reference_row_is_compared_with_the_mean_over_all_seeds():
    none = np.array([[0.5] * 20, [0.6] * 20, [0.7] * 20])
    reference = np.full((1, 20), 0.65)
    d = difference(reference, none)
    assert d["mean"] == pytest.approx(0.65 - 0.6)  # not 0.65 - 0.5 (seed 0 alone)
    assert d["seeds"] == [1, 3]


def test_a_single_value_has_no_interval():
    s = summary(np.array([[0.7]]))
    assert s["mean"] == 0.7 and s["ci95"] is None
    assert not difference(np.array([[0.7]]), np.array([[0.5]]))["excludes_zero"]


def test_holm_adjusts_step_down_and_keeps_the_order():
    assert holm([0.01, 0.04, 0.03]) == pytest.approx([0.03, 0.06, 0.06])
    assert holm([0.5]) == [0.5]
    assert holm([0.001, 0.9]) == pytest.approx([0.002, 0.9])
    assert MIN_EPISODES_FOR_STARS == 10


def test_one_row_against_one_row_is_the_paired_t_test_over_episodes():
    from scipy import stats as scipy_stats

    rng = np.random.default_rng(3)
    a, b = rng.uniform(size=(1, 20)), rng.uniform(size=(1, 20))
    d = difference(a, b)
    t = scipy_stats.ttest_rel(a[0], b[0])
    assert d["p"] == pytest.approx(t.pvalue)
    lo, hi = t.confidence_interval()
    assert d["ci95"] == pytest.approx([lo, hi])
    assert two_way_difference(a, b)["ci"] == pytest.approx(d["ci95"])


def test_a_difference_of_crossed_tables_covers_with_a_large_seed_effect():
    """Independent seeds (SD 0.2) per arm, shared episodes, an arm x episode interaction."""
    rng = np.random.default_rng(5)
    hits = 0
    for _ in range(1000):
        shared = rng.normal(0, 0.25, (1, 20))
        a = rng.normal(0, 0.2, (3, 1)) + shared + rng.normal(0, 0.05, (1, 20))
        b = rng.normal(0, 0.2, (3, 1)) + shared + rng.normal(0, 0.05, (3, 20))
        lo, hi = two_way_difference(a, b + rng.normal(0, 0.05, (3, 20)))["ci"]
        hits += lo <= 0 <= hi
    assert 0.90 <= hits / 1000 <= 0.99
