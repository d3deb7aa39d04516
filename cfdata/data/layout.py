"""The structured observation layout of CausalWorld, named once.

A structured observation is ``robot`` (28 values) followed by the stage's blocks in CausalWorld's
order: each tool block (17), each goal (11) and fixed obstacles (11). Pushing and picking have
one tool block and one goal, so an observation has 56 values (:data:`LAYOUT`); the layout of
every task is in :mod:`cfdata.data.task_layouts`. Every other module finds a variable through a
layout instead of hard-coding indices. A block belongs to one object's token of the CF model
(``owner``, 0 to K-1) or to every token (``owner`` None: the robot, fixed obstacles).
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


#: What a block of the layout is: the robot, a movable rigid object, a goal (a visual object
#: with no collision) or a fixed obstacle.
KINDS = ("robot", "object", "goal", "obstacle")


@dataclass(frozen=True)
class Block:
    """A group of fields that appears once (robot) or once per object or goal.

    ``owner``: the object (0 to K-1) whose token of the CF model the block belongs to, or None
    for a block every token carries (the robot, a fixed obstacle)."""

    prefix: str
    fields: tuple[Field, ...]
    kind: str = "robot"
    owner: int | None = None

    def __post_init__(self) -> None:
        if self.kind not in KINDS:
            raise ValueError(f"block kind {self.kind!r} is not one of {KINDS}")

    def named(self, prefix: str, owner: int | None = None) -> Block:
        """The same fields under another prefix and owner (``tool_block_2``, object 1)."""
        return Block(prefix, self.fields, self.kind, owner)

    def field_names(self) -> tuple[str, ...]:
        return tuple(f.name for f in self.fields)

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
    "object",
    0,
)
GOAL_BLOCK = Block(
    "goal_block",
    (
        Field("type", 1, "shape id"),
        Field("size", 3, "m, x y z edge lengths"),
        Field("cartesian_position", 3, "m, world frame"),
        Field("orientation", 4, "quaternion x y z w, world frame"),
    ),
    "goal",
    0,
)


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

    def __post_init__(self) -> None:
        prefixes = [b.prefix for b in self.blocks]
        if len(set(prefixes)) != len(prefixes):
            raise ValueError(f"block prefixes repeat: {prefixes}")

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

    @property
    def objects(self) -> int:
        """K: the number of object tokens (1 where no block has an owner: reaching)."""
        owners = [b.owner for b in self.blocks if b.owner is not None]
        return max(owners) + 1 if owners else 1

    def of_kind(self, kind: str) -> tuple[Block, ...]:
        """The blocks of one kind, in order (``"object"``: the movable objects)."""
        return tuple(b for b in self.blocks if b.kind == kind)

    def block(self, prefix: str) -> Block:
        for b in self.blocks:
            if b.prefix == prefix:
                return b
        raise KeyError(f"no block {prefix!r}; known: {[b.prefix for b in self.blocks]}")

    def constant_fields(self) -> tuple[str, ...]:
        """Values CausalWorld leaves un-normalised (each shape's type id): constant in a task."""
        return tuple(f"{b.prefix}.type" for b in self.blocks if "type" in b.field_names())

    def to_json(self) -> dict:
        """The layout as the format's layout record holds it: every variable's slice, the
        width, and every block with its kind, owner and fields (name, width, unit), so that a
        reader rebuilds the layout without the simulator (:meth:`from_json`)."""
        return {
            "variables": [[v, s.start, s.stop] for v, s in self._slices.items()],
            "dim": self.dim,
            "blocks": [
                [b.prefix, b.kind, b.owner, [[f.name, f.width, f.unit] for f in b.fields]]
                for b in self.blocks
            ],
        }

    @classmethod
    def from_json(cls, record: dict) -> ObservationLayout:
        """The layout of :meth:`to_json`; a record without blocks (written before they were
        stored: pushing and picking only) is :data:`LAYOUT` when its variables are LAYOUT's."""
        if "blocks" not in record:
            old = LAYOUT.to_json()
            if record == {"variables": old["variables"], "dim": old["dim"]}:
                return LAYOUT
            raise ValueError("the layout record has no blocks and is not pushing's layout")
        blocks = tuple(
            Block(prefix, tuple(Field(*f) for f in fields), kind, owner)
            for prefix, kind, owner, fields in record["blocks"]
        )
        out = cls(blocks)
        if out.to_json() != record:
            raise ValueError("the layout record's variables do not match its blocks")
        return out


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
