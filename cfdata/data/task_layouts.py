"""The structured observation layout of every supported CausalWorld task, block by block.

The order is CausalWorld's (its task's ``_task_stage_observation_keys``, checked against the
simulator in the tests): the robot, then the stage's rigid objects' blocks, then its goals, then
fixed obstacles. The CF model's token for object k is the robot, then the blocks that object owns
(its tool block, then its goal), then the blocks every token carries (a fixed obstacle), in flat
order: 56 values for pushing, picking and each of stacking2's two blocks, 67 for pick_and_place,
37 for reaching (no object: one token of the robot and the three fingertip goals).

Example:
    >>> from cfdata.data.task_layouts import layout_for
    >>> lay = layout_for("stacking2")
    >>> lay.dim, lay.objects, lay.slice("tool_block_2.cartesian_position")
    (84, 2, slice(49, 52, None))
"""

from __future__ import annotations

from cfdata.data.layout import (
    GOAL_BLOCK,
    LAYOUT,
    ROBOT,
    TOOL_BLOCK,
    Block,
    Field,
    ObservationLayout,
)

#: A fixed obstacle (pick_and_place's wall): the fields of a goal, a rigid body that never moves.
OBSTACLE = Block("obstacle", GOAL_BLOCK.fields, "obstacle", None)


def _fingertip_goal(finger: int) -> Block:
    """Reaching's goal for one fingertip (finger 60, 120 or 300 of CausalWorld's naming)."""
    return Block(
        f"goal_{finger}", (Field("cartesian_position", 3, "m, world frame"),), "goal", None
    )


#: Task name -> its observation layout.
LAYOUTS: dict[str, ObservationLayout] = {
    "reaching": ObservationLayout((ROBOT, *(_fingertip_goal(f) for f in (60, 120, 300)))),
    "pushing": LAYOUT,
    "picking": LAYOUT,
    "pick_and_place": ObservationLayout((ROBOT, TOOL_BLOCK, GOAL_BLOCK, OBSTACLE)),
    "stacking2": ObservationLayout(
        (
            ROBOT,
            TOOL_BLOCK.named("tool_block_1", 0),
            TOOL_BLOCK.named("tool_block_2", 1),
            GOAL_BLOCK.named("goal_block_1", 0),
            GOAL_BLOCK.named("goal_block_2", 1),
        )
    ),
}


def layout_for(task: str) -> ObservationLayout:
    """The observation layout of ``task``; an unknown task raises ``KeyError`` naming the
    known ones."""
    try:
        return LAYOUTS[task]
    except KeyError:
        raise KeyError(f"no observation layout for task {task!r}; known: {list(LAYOUTS)}") from None
