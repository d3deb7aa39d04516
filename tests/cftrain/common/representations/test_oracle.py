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


def test_on_stacking2_the_oracle_holds_each_blocks_mass_read_from_pybullet():
    from cfdata.sim.env import CausalWorldEnv
    from cftrain.common.wrappers import AppendRepresentation, LatchedConfounders

    oracle = OracleRep(WIDE, objects=2)
    assert oracle.width == 3  # two masses and the friction
    base = LatchedConfounders(CausalWorldEnv("stacking2", seed=0, ranges=WIDE), WIDE)
    env = AppendRepresentation(base, oracle)
    try:
        obs, info = env.reset(seed=5)
        values = info["confounders"]
        assert set(values) == {
            "tool_block_1.block_mass",
            "tool_block_2.block_mass",
            "floor_friction",
        }
        masses = [values[f"tool_block_{k}.block_mass"][0] for k in (1, 2)]
        assert masses[0] != masses[1]  # drawn for each block
        assert all(0.045 < m <= 0.4 for m in masses)  # from the range, beyond space A (seeded)
        assert masses == [
            base.unwrapped.physical_value(t, f"tool_block_{k}")[0]
            for k, t in ((1, WIDE[0].target), (2, WIDE[0].target))
        ]
        want = [WIDE[0].normalise(m) for m in masses] + [
            WIDE[1].normalise(values["floor_friction"][0])
        ]
        np.testing.assert_allclose(obs[84:], want, rtol=1e-6)
    finally:
        env.close()
