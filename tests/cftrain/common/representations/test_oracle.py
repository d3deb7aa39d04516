"""``oracle`` (privileged): the true confounder values, normalised over the training ranges,
clipped beyond them and counted."""

import numpy as np

from cftrain.common.representations import get
from cftrain.common.representations.oracle import OracleRep
from tests.cftrain.common.representations.world import WIDE, D, world


def test_the_oracle_clips_values_beyond_its_training_ranges_and_counts_them():
    oracle = OracleRep(WIDE)
    inside = oracle.reset(None, {"confounders": {"block_mass": (0.2,), "floor_friction": (0.5,)}})
    assert np.all(np.abs(inside) < 1) and oracle.clipped == 0
    beyond = oracle.reset(None, {"confounders": {"block_mass": (0.6,), "floor_friction": (0.5,)}})
    assert beyond[0] == 1.0 and oracle.clipped == 1


def test_the_oracle_appends_the_true_values_normalised():
    env = world(OracleRep(WIDE))
    obs, info = env.reset(seed=3)
    expected = [r.normalise(info["confounders"][r.target.value][0]) for r in WIDE]
    np.testing.assert_allclose(obs[D:], expected, rtol=1e-6)
    assert np.all(np.abs(obs[D:]) <= 1.0)
    step_obs, *_ = env.step(np.zeros(9, np.float32))
    np.testing.assert_array_equal(step_obs[D:], obs[D:])
    env.close()


def test_the_oracle_is_privileged_and_reads_the_ranged_confounders():
    arm = get("oracle")
    assert arm.privileged and arm.needs_confounder_range and not arm.needs_cf_model
