"""The layout a recording opens on: the 3D scene(s) and events on the left, plots on the right."""

from __future__ import annotations

from cfdata.data.layout import LAYOUT, ObservationLayout
from cfdata.viz.scene import KEY_ORIGIN

ROBOT_NAME = "trifingeredu"  # the URDF's robot name: its meshes lie under ROOT/<name>
#: Where the 3D views' camera starts (metres, z up): above the arena, looking at its centre.
EYE = (0.42, -0.52, 0.48)
LOOK_AT = (0.0, 0.0, 0.12)
#: The tab each block's plots open on (when that variable is plotted).
FIRST_TAB = ("end_effector_positions", "cartesian_position")


def blueprint(
    rrb,
    scenes: list[tuple[str, str]],
    plots: list[str],
    window: int,
    layout: ObservationLayout = LAYOUT,
):
    """``scenes``: (root entity, title) of each 3D view, side by side. ``plots``: the series
    roots under ``/plots``, e.g. ``tool_block/cartesian_position`` or ``error/z``: variables
    are grouped in one tab set per layout block, anything else gets a view of its own. The
    plots show ``window`` steps either side of the time cursor (about one window)."""
    views = [
        rrb.Spatial3DView(
            origin=root,
            name=title,
            overrides={
                f"{root}/{ROBOT_NAME}/collision_geometries": rrb.EntityBehavior(visible=False)
            },
            eye_controls=rrb.EyeControls3D(
                position=EYE, look_target=LOOK_AT, eye_up=(0.0, 0.0, 1.0)
            ),
        )
        for root, title in scenes
    ]
    around = rrb.VisibleTimeRange(
        "step",
        start=rrb.TimeRangeBoundary.cursor_relative(seq=-window),
        end=rrb.TimeRangeBoundary.cursor_relative(seq=window),
    )

    def series(p: str):
        name = p.split("/", 1)[-1].replace("_", " ") if "/" in p else p
        if p.startswith("error/"):
            name = "error: " + name
        # no legend over the lines: the key (KEY_ORIGIN) names each colour, hovering a line
        # names its dimension
        return rrb.TimeSeriesView(
            origin=f"/plots/{p}",
            name=name,
            time_ranges=around,
            plot_legend=rrb.PlotLegend(visible=False),
        )

    blocks = [b.prefix for b in layout.blocks]
    right = []
    for block in blocks:
        mine = [p for p in plots if p.split("/")[0] == block]
        if mine:
            first = next((i for i, p in enumerate(mine) if p.endswith(FIRST_TAB)), 0)
            right.append(rrb.Tabs(*map(series, mine), name=block, active_tab=first))
    right += [series(p) for p in plots if p.split("/")[0] not in blocks]
    left = rrb.Vertical(
        rrb.Horizontal(*views),
        rrb.Horizontal(
            rrb.TextLogView(origin="/events", name="events"),
            rrb.TextDocumentView(origin=KEY_ORIGIN, name="key"),
            column_shares=[3, 1],
        ),
        row_shares=[5, 1],
    )
    return rrb.Blueprint(
        rrb.Horizontal(left, rrb.Vertical(*right), column_shares=[3, 2]),
        collapse_panels=True,
    )
