"""What an intervention can change, when, and in which space: the names, with no dependencies, so
that configs and command lines can use them without loading numpy or the simulator."""

from __future__ import annotations

from enum import StrEnum

from cfdata.base.errors import InterventionError


class Target(StrEnum):
    """Variables that can be intervened on (pushing and picking)."""

    BLOCK_MASS = "block_mass"
    BLOCK_SIZE = "block_size"
    BLOCK_POSE = "block_pose"
    GOAL_POSE = "goal_pose"
    GOAL_SIZE = "goal_size"
    FLOOR_FRICTION = "floor_friction"
    STAGE_FRICTION = "stage_friction"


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
