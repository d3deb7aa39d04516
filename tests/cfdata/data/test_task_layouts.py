"""Every task's observation layout, block by block, against CausalWorld's own observation keys."""

import pytest

from cfdata.data.layout import LAYOUT, ObservationLayout
from cfdata.data.task_layouts import LAYOUTS, layout_for
from cfdata.data.tasks import TASK_NAMES, task_spec
from cfdata.sim.world import WorldSpec

#: Measured in CausalWorld 1.2 (structured observations): 28 robot values, then the stage's.
DIMS = {"reaching": 37, "pushing": 56, "picking": 56, "pick_and_place": 67, "stacking2": 84}


def test_every_task_has_a_layout_and_a_pretrained_actor():
    assert set(TASK_NAMES) == set(LAYOUTS) == set(DIMS)
    for task in TASK_NAMES:
        assert task_spec(task).layout.dim == DIMS[task]
        assert task_spec(task).pretrained_actor.startswith(task)


@pytest.mark.parametrize("task", ["reaching", "pick_and_place", "stacking2"])
def test_the_layout_is_causal_worlds_stage_observation_key_by_key(task):
    world = WorldSpec(task).build()
    try:
        stage = world._stage._stage_observations
        keys = world.get_task()._task_stage_observation_keys
        widths = [len(stage._lower_bounds[k]) for k in keys]
        assert world.observation_space.shape == (DIMS[task],)
    finally:
        world.close()
    lay = layout_for(task)
    ours = [(v.replace(".", "_"), s.stop - s.start) for v, s in lay._slices.items()]
    assert ours[4:] == list(zip(keys, widths, strict=True))  # after the robot's four fields


def test_stacking2_has_two_object_tokens_of_the_same_width():
    lay = layout_for("stacking2")
    assert lay.objects == 2
    assert [b.prefix for b in lay.of_kind("object")] == ["tool_block_1", "tool_block_2"]
    assert [b.owner for b in lay.blocks] == [None, 0, 1, 0, 1]
    assert layout_for("pick_and_place").objects == layout_for("reaching").objects == 1
    assert layout_for("pick_and_place").block("obstacle").owner is None


@pytest.mark.parametrize("task", TASK_NAMES)
def test_the_layout_record_rebuilds_the_layout(task):
    import json

    record = json.loads(json.dumps(layout_for(task).to_json()))  # as a file holds it
    assert ObservationLayout.from_json(record) == layout_for(task)


def test_a_record_without_blocks_is_pushings_layout_and_anything_else_is_refused():
    old = {k: v for k, v in LAYOUT.to_json().items() if k != "blocks"}
    assert ObservationLayout.from_json(old) is LAYOUT
    with pytest.raises(ValueError, match="not pushing's"):
        ObservationLayout.from_json({**old, "dim": 84})
    damaged = {**layout_for("stacking2").to_json(), "dim": 56}
    with pytest.raises(ValueError, match="do not match"):
        ObservationLayout.from_json(damaged)
