"""One typed API for interventions: what to change, to which value, when, and in which space.

CausalWorld takes nested dicts and answers a refused intervention with a logged warning; here an
:class:`Intervention` is validated against the chosen space before it reaches the simulator and a
refusal raises :class:`~cfdata.base.errors.InterventionError`.
"""

from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np

from cfdata.base.errors import InterventionError, TargetNotInSpaceError
from cfdata.data.targets import (
    DEFAULT_OBJECT,
    OBJECT_TARGETS,
    Scope,
    Space,
    Target,
    parse_targets,
)

__all__ = [
    "VALUE_WIDTH",
    "Intervention",
    "InterventionEvent",
    "Scope",
    "Space",
    "Target",
    "OBJECT_TARGETS",
    "bounds",
    "check_in_space",
    "current_value",
    "object_of",
    "parse_targets",
    "sample",
    "to_causal_world",
]


#: Value layout per target. Poses are (r, theta, z, yaw): CausalWorld's cylindrical position
#: and the yaw of the euler orientation, the coordinates its spaces are defined in.
VALUE_WIDTH = {
    Target.BLOCK_MASS: 1,
    Target.BLOCK_SIZE: 3,
    Target.BLOCK_POSE: 4,
    Target.GOAL_POSE: 4,
    Target.GOAL_SIZE: 3,
    Target.FLOOR_FRICTION: 1,
    Target.STAGE_FRICTION: 1,
}
#: Objects that stand for several: stacking2's goal tower, whose pose places both goal blocks
#: (CausalWorld's task-level variable) -> the block its pose is read from and the factor of that
#: block's height that gives the tower's.
TOWERS = {"goal_tower": ("goal_block_1", 2.0)}


@dataclass(frozen=True)
class Intervention:
    """A do-intervention ``do(target = value)``.

    Example:
        >>> from cfdata.data.interventions import Intervention
        >>> from cfdata.data.targets import Target
        >>> iv = Intervention(Target.BLOCK_MASS, 0.03)
        >>> iv.value, iv.scope.value, iv.space.value, iv.label
        ((0.03,), 'start', 'A', 'block_mass')
        >>> Intervention(Target.BLOCK_MASS, 0.03, obj="tool_block_2").label
        'tool_block_2.block_mass'
    """

    target: Target
    value: tuple[float, ...]
    scope: Scope = Scope.START
    step: int = 0
    space: Space = Space.A
    #: The CausalWorld object intervened on (its observation prefix, ``tool_block_2``); None:
    #: the target's default object (``tool_block``, ``goal_block``), or none for a friction.
    obj: str | None = None

    @property
    def object_name(self) -> str:
        """The CausalWorld object this intervention changes (raises for a friction)."""
        return object_of(self.target, self.obj)

    @property
    def label(self) -> str:
        """The name the recording gives this intervention's value: the target, prefixed with
        its object where one is named (``tool_block_2.block_mass``)."""
        return self.target.value if self.obj is None else f"{self.obj}.{self.target.value}"

    def __post_init__(self) -> None:
        object.__setattr__(self, "target", Target(self.target))
        object.__setattr__(self, "scope", Scope(self.scope))
        object.__setattr__(self, "space", Space(self.space))
        value = tuple(float(v) for v in np.atleast_1d(self.value))
        if self.target in (Target.BLOCK_SIZE, Target.GOAL_SIZE) and len(value) == 1:
            value = value * 3  # a cube of that edge
        if len(value) != VALUE_WIDTH[self.target]:
            raise InterventionError(
                f"{self.target} takes {VALUE_WIDTH[self.target]} value(s), got {len(value)}"
            )
        if not np.all(np.isfinite(value)):
            raise InterventionError(f"{self.target} value {value} is not finite")
        if self.obj is not None and self.target not in OBJECT_TARGETS:
            raise InterventionError(f"{self.target} is not a target of one object")
        object.__setattr__(self, "value", value)


def object_of(target: Target, obj: str | None = None) -> str:
    """The CausalWorld object of an object target: ``obj``, or the target's default one."""
    if target not in OBJECT_TARGETS:
        raise InterventionError(f"{target} is not a target of one object")
    return DEFAULT_OBJECT[target] if obj is None else obj


@dataclass(frozen=True)
class InterventionEvent:
    """What happened when an intervention was attempted (recorded on its own topic)."""

    intervention: Intervention
    value_before: tuple[float, ...]
    value_after: tuple[float, ...]
    accepted: bool
    episode_step: int = field(default=0)
    #: For a step-scope intervention, the observation it produced (D,), else None.
    observation: tuple[float, ...] | None = None


def bounds(target: Target, space: dict, obj: str | None = None) -> tuple[np.ndarray, np.ndarray]:
    """Lower and upper bound of ``target``'s value (on object ``obj``, :func:`object_of`) in a
    CausalWorld space dict."""
    obj = object_of(target, obj) if target in OBJECT_TARGETS else None
    try:
        if target in (Target.FLOOR_FRICTION, Target.STAGE_FRICTION):
            lo, hi = np.asarray(space[target.value], float)
        elif target is Target.BLOCK_MASS:
            lo, hi = np.asarray(space[obj]["mass"], float)
        elif target in (Target.BLOCK_SIZE, Target.GOAL_SIZE):
            lo, hi = np.asarray(space[obj]["size"], float)
        else:
            cyl = np.asarray(space[obj]["cylindrical_position"], float)
            eul = np.asarray(space[obj]["euler_orientation"], float)
            lo = np.append(cyl[0], eul[0][2])
            hi = np.append(cyl[1], eul[1][2])
        # CausalWorld gives some angle ranges high first (pick_and_place's goal): the same interval
        lo, hi = np.minimum(lo, hi), np.maximum(lo, hi)
    except KeyError:
        on = "" if obj is None else f" of {obj}"
        raise TargetNotInSpaceError(
            f"{target}{on} cannot be intervened on in this task (its spaces do not vary it)"
        ) from None
    return np.atleast_1d(lo), np.atleast_1d(hi)


def check_in_space(iv: Intervention, space: dict) -> None:
    """Raise :class:`InterventionError` if ``iv.value`` lies outside ``space``."""
    lo, hi = bounds(iv.target, space, iv.obj)
    value = np.asarray(iv.value)
    # Pose bounds for theta/yaw are [-pi, pi]; allow for float rounding at the edges.
    if np.any(value < lo - 1e-9) or np.any(value > hi + 1e-9):
        raise InterventionError(
            f"{iv.label}={list(iv.value)} is outside space {iv.space.value} "
            f"[{lo.tolist()}, {hi.tolist()}]"
        )


def sample(
    target: Target,
    space: dict,
    rng: np.random.Generator,
    sp: Space = Space.A,
    scope: Scope = Scope.START,
    step: int = 0,
    obj: str | None = None,
) -> Intervention:
    """Draw a value uniformly from ``target``'s bounds (on object ``obj``) with the project's
    own generator."""
    lo, hi = bounds(target, space, obj)
    value = rng.uniform(lo, hi)
    if target in (Target.BLOCK_SIZE, Target.GOAL_SIZE):
        value = np.full(3, value[0])  # cubes, as in CausalWorld's spaces
    return Intervention(target, tuple(value), scope=scope, step=step, space=sp, obj=obj)


def to_causal_world(iv: Intervention) -> list[dict]:
    """The CausalWorld intervention dicts for ``iv``.

    Several dicts when CausalWorld would drop parts of one (mass and friction in one dict
    apply only the mass); each dict is applied separately.
    """
    v = list(iv.value)
    if iv.target in (Target.FLOOR_FRICTION, Target.STAGE_FRICTION):
        return [{iv.target.value: v[0]}]
    obj = iv.object_name
    if obj in TOWERS:  # CausalWorld applies a tower's position or, without one, its orientation
        return [
            {obj: {"cylindrical_position": np.array(v[:3])}},
            {obj: {"euler_orientation": np.array([0.0, 0.0, v[3]])}},
        ]
    if iv.target is Target.BLOCK_MASS:
        return [{obj: {"mass": v[0]}}]
    if iv.target in (Target.BLOCK_SIZE, Target.GOAL_SIZE):
        return [{obj: {"size": np.array(v)}}]
    return [
        {
            obj: {
                "cylindrical_position": np.array(v[:3]),
                "euler_orientation": np.array([0.0, 0.0, v[3]]),
            }
        }
    ]


def latch_groups(items: list[Intervention]) -> list[list[int]]:
    """Positions of ``items`` grouped into the CausalWorld calls that latch them: interventions
    on different objects share one dict (one call, one feasibility check), anything else (a
    friction, a second target of the same object) gets a call of its own. Friction goes first:
    the recorded world is then the one the items give one by one, bit for bit (tested).

    Example:
        >>> from cfdata.data.interventions import Intervention, latch_groups
        >>> from cfdata.data.targets import Target
        >>> mass, friction, goal = (
        ...     Intervention(Target.BLOCK_MASS, (0.05,)),
        ...     Intervention(Target.FLOOR_FRICTION, (0.5,)),
        ...     Intervention(Target.GOAL_POSE, (0.1, 0.0, 0.0325, 0.0)),
        ... )
        >>> latch_groups([mass, friction, goal])
        [[1], [0, 2]]
    """
    single = [iv.target not in OBJECT_TARGETS or iv.object_name in TOWERS for iv in items]
    alone = [[i] for i in range(len(items)) if single[i]]
    shared: list[list[int]] = []
    for i, iv in enumerate(items):
        if not single[i]:
            group = next(
                (g for g in shared if iv.object_name not in {items[j].object_name for j in g}),
                None,
            )
            if group is None:
                shared.append([i])
            else:
                group.append(i)
    return alone + shared


def merged_calls(group: list[Intervention]) -> list[dict]:
    """The CausalWorld dicts that apply one group of :func:`latch_groups`: an intervention's own
    dicts, or one dict holding every object of the group."""
    if len(group) == 1:
        return to_causal_world(group[0])
    out: dict = {}
    for iv in group:
        (d,) = to_causal_world(iv)
        out.update(d)
    return [out]


def current_value(target: Target, variables: dict, obj: str | None = None) -> tuple[float, ...]:
    """The present value of ``target`` (on object ``obj``) read from
    ``get_current_state_variables()`` (or from the stage's part of it, which holds every key
    read here)."""
    if target in (Target.FLOOR_FRICTION, Target.STAGE_FRICTION):
        return (float(variables[target.value]),)
    name = object_of(target, obj)
    if name in TOWERS:
        block, factor = TOWERS[name]
        r, theta, z, yaw = current_value(target, variables, block)
        return (r, theta, z * factor, yaw)
    obj = variables[name]
    if target is Target.BLOCK_MASS:
        return (float(obj["mass"]),)
    if target in (Target.BLOCK_SIZE, Target.GOAL_SIZE):
        return tuple(float(x) for x in obj["size"])
    x, y, z, w = (float(q) for q in obj["orientation"])
    yaw = float(np.arctan2(2 * (w * z + x * y), 1 - 2 * (y * y + z * z)))
    return (*(float(c) for c in obj["cylindrical_position"]), yaw)
