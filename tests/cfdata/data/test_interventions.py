import numpy as np
import pytest

from cfdata.base.errors import InterventionError
from cfdata.data import interventions as ivs
from cfdata.data.interventions import Intervention, Scope, Space, Target

SPACE_A = {
    "tool_block": {
        "mass": np.array([0.015, 0.045]),
        "size": np.array([[0.055] * 3, [0.075] * 3]),
        "cylindrical_position": np.array([[0, -np.pi, 0.0325], [0.11, np.pi, 0.0325]]),
        "euler_orientation": np.array([[0, 0, -np.pi], [0, 0, np.pi]]),
    },
    "floor_friction": np.array([0.3, 0.6]),
}


def test_value_width_is_checked_and_sizes_broadcast_to_cubes():
    assert Intervention(Target.BLOCK_SIZE, 0.06).value == (0.06, 0.06, 0.06)
    with pytest.raises(InterventionError, match="takes 4"):
        Intervention(Target.BLOCK_POSE, (0.1, 0.0))
    with pytest.raises(InterventionError, match="not finite"):
        Intervention(Target.BLOCK_MASS, float("nan"))


def test_out_of_space_value_is_refused_with_the_bounds():
    ivs.check_in_space(Intervention(Target.BLOCK_MASS, 0.03), SPACE_A)
    with pytest.raises(InterventionError, match=r"outside space A"):
        ivs.check_in_space(Intervention(Target.BLOCK_MASS, 0.08), SPACE_A)


def test_target_missing_from_the_task_space_is_an_error():
    with pytest.raises(InterventionError, match="cannot be intervened"):
        ivs.bounds(Target.GOAL_POSE, SPACE_A)


def test_sampling_uses_the_given_generator_and_stays_in_bounds():
    a = [ivs.sample(Target.BLOCK_POSE, SPACE_A, np.random.default_rng(3)) for _ in range(2)]
    assert a[0] == a[1]
    rng = np.random.default_rng(0)
    for _ in range(50):
        ivs.check_in_space(ivs.sample(Target.FLOOR_FRICTION, SPACE_A, rng), SPACE_A)


def test_causal_world_dicts_send_each_variable_separately():
    (d,) = ivs.to_causal_world(Intervention(Target.FLOOR_FRICTION, 0.4))
    assert d == {"floor_friction": 0.4}
    (pose,) = ivs.to_causal_world(Intervention(Target.GOAL_POSE, (0.05, 1.0, 0.0325, 0.5)))
    assert set(pose["goal_block"]) == {"cylindrical_position", "euler_orientation"}


def test_parse_targets_rejects_unknown_names():
    assert ivs.parse_targets("block_mass, floor_friction") == [
        Target.BLOCK_MASS,
        Target.FLOOR_FRICTION,
    ]
    with pytest.raises(InterventionError, match="unknown intervention target 'mass'"):
        ivs.parse_targets("mass")


def test_enums_accept_their_string_values():
    iv = Intervention("block_mass", 0.02, scope="step", step=4, space="B")
    assert (iv.target, iv.scope, iv.space) == (Target.BLOCK_MASS, Scope.STEP, Space.B)
