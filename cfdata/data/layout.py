"""The structured observation layout of CausalWorld pushing and picking, named once.

A structured observation is ``robot`` (28 values) followed, per object, by the tool block (17)
and then, per goal, the goal block (11). Pushing and picking have one object and one goal, so an
observation has 56 values. Every other module finds a variable through :data:`LAYOUT` instead of
hard-coding indices.
"""

from __future__ import annotations

from dataclasses import dataclass
from functools import cached_property


@dataclass(frozen=True)
class Field:
    """One named variable of the observation, its width and its physical unit (after
    denormalisation; see :class:`cfdata.format.denormalise.Denormaliser`)."""

    name: str
    width: int
    unit: str = ""


@dataclass(frozen=True)
class Block:
    """A group of fields that appears once (robot) or once per object or goal."""

    prefix: str
    fields: tuple[Field, ...]

    @property
    def width(self) -> int:
        return sum(f.width for f in self.fields)


ROBOT = Block(
    "robot",
    (
        Field("time_left_for_task", 1, "s"),
        Field("joint_positions", 9, "rad"),
        Field("joint_velocities", 9, "rad/s"),
        Field("end_effector_positions", 9, "m, world frame, 3 per fingertip"),
    ),
)
TOOL_BLOCK = Block(
    "tool_block",
    (
        Field("type", 1, "shape id"),
        Field("size", 3, "m, x y z edge lengths"),
        Field("cartesian_position", 3, "m, world frame"),
        Field("orientation", 4, "quaternion x y z w, world frame"),
        Field("linear_velocity", 3, "m/s, world frame"),
        Field("angular_velocity", 3, "rad/s, world frame"),
    ),
)
GOAL_BLOCK = Block(
    "goal_block",
    (
        Field("type", 1, "shape id"),
        Field("size", 3, "m, x y z edge lengths"),
        Field("cartesian_position", 3, "m, world frame"),
        Field("orientation", 4, "quaternion x y z w, world frame"),
    ),
)

#: Values CausalWorld leaves un-normalised (type ids): constant within a task.
CONSTANT_FIELDS = ("tool_block.type", "goal_block.type")


@dataclass(frozen=True)
class ObservationLayout:
    """The flat observation as an ordered list of blocks.

    Example:
        >>> from cfdata.data.layout import LAYOUT
        >>> LAYOUT.dim
        56
        >>> LAYOUT.slice("tool_block.cartesian_position")
        slice(32, 35, None)
    """

    blocks: tuple[Block, ...]

    @cached_property
    def _slices(self) -> dict[str, slice]:
        out: dict[str, slice] = {}
        start = 0
        for block in self.blocks:
            for f in block.fields:
                out[f"{block.prefix}.{f.name}"] = slice(start, start + f.width)
                start += f.width
        return out

    @property
    def dim(self) -> int:
        return sum(b.width for b in self.blocks)

    @property
    def variables(self) -> tuple[str, ...]:
        """Variable names in order, e.g. ``"robot.joint_positions"``."""
        return tuple(self._slices)

    def slice(self, variable: str) -> slice:
        """Index range of one variable; raises ``KeyError`` with the known names otherwise."""
        try:
            return self._slices[variable]
        except KeyError:
            raise KeyError(
                f"unknown observation variable {variable!r}; known: {self.variables}"
            ) from None

    def names(self) -> tuple[str, ...]:
        """One name per observation value, e.g. ``"robot.joint_positions[3]"``."""
        out: list[str] = []
        for var, s in self._slices.items():
            width = s.stop - s.start
            out.extend([var] if width == 1 else [f"{var}[{i}]" for i in range(width)])
        return tuple(out)

    def units(self) -> dict[str, str]:
        """Variable (``"tool_block.orientation"``) -> its unit."""
        return {f"{b.prefix}.{f.name}": f.unit for b in self.blocks for f in b.fields}

    def to_json(self) -> dict:
        return {
            "variables": [[v, s.start, s.stop] for v, s in self._slices.items()],
            "dim": self.dim,
        }


#: Layout of pushing and picking (one tool block, one goal).
LAYOUT = ObservationLayout((ROBOT, TOOL_BLOCK, GOAL_BLOCK))

#: The world frame's name: the parent of every /tf transform and the URDF's root link.
ROOT_FRAME = "world"
#: The world frame: origin at the centre of the arena floor, z up, metres (pybullet's).
WORLD_FRAME = "origin at the centre of the arena floor, x y on the floor, z up; metres"
#: What an action is: CausalWorld's ``joint_positions`` action mode, normalised.
ACTIONS = (
    "9 target joint positions (finger 0, 120, 240: upper, middle, lower), normalised to [-1, 1] "
    "over the joint limits; held for skip_frame 3 simulator steps (dt 0.012 s)"
)
ACTION_LOW = -1.0
ACTION_HIGH = 1.0

#: Number of joints of the TriFinger robot (three fingers of three joints).
N_JOINTS = 9
#: The URDF joint of each ``robot.joint_positions`` value (finger 0, 120, 240; upper, middle,
#: lower), as named in the TriFinger URDF that ships with causal-world.
JOINT_NAMES = tuple(
    f"{joint}_{finger}"
    for finger in (0, 120, 240)
    for joint in (
        "finger_base_to_upper_joint",
        "finger_upper_to_middle_joint",
        "finger_middle_to_lower_joint",
    )
)
#: The URDF link of each fingertip in ``robot.end_effector_positions``.
TIP_FRAMES = ("finger_tip_link_0", "finger_tip_link_120", "finger_tip_link_240")
