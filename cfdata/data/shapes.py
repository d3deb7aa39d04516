"""The shapes of a task's scene, from its observation layout: each object, goal and obstacle with
where its pose and size are in an observation, its colour and its geometry.

A block with a size is a box (tool blocks, goals of pushing to stacking2, pick_and_place's
wall); reaching's fingertip goals have a position only and are spheres of CausalWorld's default
radius. Every scene writer (the MCAP scene channels, the URDF, Rerun) draws from here.

Example:
    >>> from cfdata.data.shapes import shapes
    >>> from cfdata.data.task_layouts import layout_for
    >>> [(s.name, s.geometry) for s in shapes(layout_for("stacking2"))][:2]
    [('tool_block_1', 'box'), ('tool_block_2', 'box')]
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from cfdata.data.layout import ObservationLayout

#: CausalWorld's sphere goals (reaching): radius 0.015 m.
SPHERE_DIAMETER = 0.03
#: RGBA per kind; movable objects cycle through their own colours (stacking2: red, blue).
OBJECT_COLORS = ((0.85, 0.15, 0.15, 1.0), (0.15, 0.35, 0.85, 1.0), (0.9, 0.7, 0.1, 1.0))
GOAL_COLOR = (0.2, 0.8, 0.2, 0.4)
OBSTACLE_COLOR = (0.5, 0.5, 0.5, 1.0)


@dataclass(frozen=True)
class Shape:
    """One object of the scene: ``name`` is its block prefix, /tf frame and URDF link."""

    name: str
    kind: str
    color: tuple[float, float, float, float]
    position: slice
    orientation: slice | None
    size: slice | None

    @property
    def geometry(self) -> str:
        return "box" if self.size is not None else "sphere"

    def positions(self, raw: np.ndarray) -> np.ndarray:
        """(N, D) observations in physical units -> (N, 3) positions."""
        return raw[:, self.position]

    def rotations(self, raw: np.ndarray) -> np.ndarray:
        """(N, D) -> (N, 4) quaternions x y z w (the identity without an orientation)."""
        if self.orientation is None:
            return np.broadcast_to(np.array([0.0, 0.0, 0.0, 1.0]), (len(raw), 4))
        return raw[:, self.orientation]

    def sizes(self, raw: np.ndarray) -> np.ndarray:
        """(N, D) -> (N, 3) box edges, or the sphere's diameter three times."""
        if self.size is None:
            return np.full((len(raw), 3), SPHERE_DIAMETER)
        return raw[:, self.size]


def shapes(layout: ObservationLayout) -> tuple[Shape, ...]:
    """Every block of ``layout`` with a position that is not the robot, in layout order."""
    out = []
    objects = 0
    for b in layout.blocks:
        names = b.field_names()
        if b.kind == "robot" or "cartesian_position" not in names:
            continue
        if b.kind == "object":
            color = OBJECT_COLORS[objects % len(OBJECT_COLORS)]
            objects += 1
        else:
            color = GOAL_COLOR if b.kind == "goal" else OBSTACLE_COLOR

        def var(field: str, prefix: str = b.prefix, names: tuple = names) -> slice | None:
            return layout.slice(f"{prefix}.{field}") if field in names else None

        out.append(
            Shape(
                b.prefix,
                b.kind,
                color,
                layout.slice(f"{b.prefix}.cartesian_position"),
                var("orientation"),
                var("size"),
            )
        )
    return tuple(out)


def tracked(layout: ObservationLayout) -> tuple[tuple[str, slice], ...]:
    """What a prediction of ``layout``'s observations is judged and drawn by: each movable
    object's position (name, (3,) slice), or, in a task with none (reaching), each fingertip's.

    Example:
        >>> from cfdata.data.shapes import tracked
        >>> from cfdata.data.task_layouts import layout_for
        >>> [name for name, _ in tracked(layout_for("reaching"))]
        ['tip 0', 'tip 1', 'tip 2']
    """
    objects = [(s.name, s.position) for s in shapes(layout) if s.kind == "object"]
    if objects:
        return tuple(objects)
    tips = layout.slice("robot.end_effector_positions")
    return tuple((f"tip {k}", slice(tips.start + 3 * k, tips.start + 3 * k + 3)) for k in range(3))
