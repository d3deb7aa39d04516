from cfdata.data.layout import GOAL_BLOCK, LAYOUT, ROBOT, TOOL_BLOCK


def test_layout_matches_causalworld_structured_observation():
    assert (ROBOT.width, TOOL_BLOCK.width, GOAL_BLOCK.width) == (28, 17, 11)
    assert LAYOUT.dim == 56
    assert LAYOUT.slice("robot.time_left_for_task") == slice(0, 1)
    assert LAYOUT.slice("tool_block.type") == slice(28, 29)
    assert LAYOUT.slice("goal_block.orientation") == slice(52, 56)


def test_names_cover_every_value_once():
    names = LAYOUT.names()
    assert len(names) == LAYOUT.dim == len(set(names))
    assert names[1] == "robot.joint_positions[0]"


def test_unknown_variable_lists_known_names():
    import pytest

    with pytest.raises(KeyError, match="known"):
        LAYOUT.slice("tool_block.mass")


def test_package_exports_resolve():
    import cfdata

    assert cfdata.LAYOUT is LAYOUT
    assert callable(cfdata.open_recording) and cfdata.Target.BLOCK_MASS.value == "block_mass"
