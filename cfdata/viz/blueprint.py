"""The layout a recording opens on: the 3D scene(s) and events on the left, plots on the right."""

from __future__ import annotations

from cfdata.layout import LAYOUT

ROBOT_NAME = "trifingeredu"  # the URDF's robot name: its entities lie under ROOT/robot/<name>


def blueprint(rrb, scenes: list[tuple[str, str]], plots: list[str]):
    """``scenes``: (root entity, title) of each 3D view, side by side. ``plots``: the entity
    roots under ``/plots`` that hold series: layout blocks (``tool_block``) first, then others
    (``error/z``) in the order given."""
    views = [
        rrb.Spatial3DView(
            origin=root,
            name=title,
            overrides={
                f"{root}/robot/{ROBOT_NAME}/collision_geometries": rrb.EntityBehavior(visible=False)
            },
        )
        for root, title in scenes
    ]
    order = [b.prefix for b in LAYOUT.blocks]
    first = {p: (order.index(p) if p in order else len(order), i) for i, p in enumerate(plots)}
    series = [
        rrb.TimeSeriesView(origin=f"/plots/{p}", name=p.replace("_", " ").replace("/", ": "))
        for p in sorted(dict.fromkeys(plots), key=first.get)
    ]
    left = rrb.Vertical(
        rrb.Horizontal(*views),
        rrb.TextLogView(origin="/events", name="events"),
        row_shares=[5, 1],
    )
    return rrb.Blueprint(
        rrb.Horizontal(left, rrb.Vertical(*series), column_shares=[3, 2]),
        collapse_panels=True,
    )
