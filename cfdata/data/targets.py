"""What an intervention can change, when, and in which space: the names, with no dependencies, so
that configs and command lines can use them without loading numpy or the simulator."""

from __future__ import annotations

from enum import StrEnum

from cfdata.base.errors import InterventionError


class Target(StrEnum):
    """Variables that can be intervened on (a block's or goal's on one object)."""

    BLOCK_MASS = "block_mass"
    BLOCK_SIZE = "block_size"
    BLOCK_POSE = "block_pose"
    GOAL_POSE = "goal_pose"
    GOAL_SIZE = "goal_size"
    FLOOR_FRICTION = "floor_friction"
    STAGE_FRICTION = "stage_friction"


#: Each object target's default object: the one block or goal of pushing, picking and
#: pick_and_place. In a task with several (stacking2's ``tool_block_1`` and ``tool_block_2``,
#: reaching's ``goal_60``, ...) an intervention names its object
#: (:attr:`cfdata.data.interventions.Intervention.obj`).
DEFAULT_OBJECT = {
    Target.BLOCK_MASS: "tool_block",
    Target.BLOCK_SIZE: "tool_block",
    Target.BLOCK_POSE: "tool_block",
    Target.GOAL_POSE: "goal_block",
    Target.GOAL_SIZE: "goal_block",
}
#: The targets of one object (a block or a goal), as opposed to the arena's frictions.
OBJECT_TARGETS = frozenset(DEFAULT_OBJECT)
#: The layout kind of each object target's object (:data:`cfdata.data.layout.KINDS`).
OBJECT_KIND = {t: ("goal" if t.value.startswith("goal") else "object") for t in DEFAULT_OBJECT}


def labelled(values: dict[str, tuple[float, ...]], target: Target) -> list[tuple[float, ...]]:
    """The values of ``target`` among values keyed by intervention label, in their order: one
    for ``block_mass`` in pushing, each block's (``tool_block_1.block_mass``, ...) in stacking2.

    Example:
        >>> from cfdata.data.targets import labelled
        >>> from cfdata.data.targets import Target
        >>> labelled({"tool_block_1.block_mass": (0.02,), "floor_friction": (0.4,),
        ...           "tool_block_2.block_mass": (0.03,)}, Target.BLOCK_MASS)
        [(0.02,), (0.03,)]
    """
    return [v for k, v in values.items() if k.rpartition(".")[2] == target.value]


class Scope(StrEnum):
    """``start``: latched into the episode start. ``step``: applied at step ``t`` mid-episode."""

    START = "start"
    STEP = "step"


class Space(StrEnum):
    """CausalWorld's intervention spaces: A (training), B (held out) or their union; ``range``:
    the explicit confounder ranges of a recording or run (:mod:`cfdata.sim.ranges`)."""

    A = "A"
    B = "B"
    AB = "AB"
    RANGE = "range"

    @property
    def causal_world_name(self) -> str:
        return {"A": "space_a", "B": "space_b", "AB": "space_a_b", "range": "space_a_b"}[self.value]


def parse_targets(names: str | list[str]) -> list[Target]:
    """``"block_mass,floor_friction"`` -> targets, with a clear error for unknown names."""
    items = names.split(",") if isinstance(names, str) else names
    out = []
    for name in (n.strip() for n in items):
        if not name:
            continue
        try:
            out.append(Target(name))
        except ValueError:
            known = ", ".join(t.value for t in Target)
            raise InterventionError(
                f"unknown intervention target {name!r}; known: {known}"
            ) from None
    return out
