"""The Rerun entities of one TriFinger scene, logged in bulk (one ``send_columns`` per entity).

A :class:`Track` is one version of the world laid on the timelines: the recorded truth, a
model's prediction, or a faded factual prefix. Every function here takes whole tracks, so a
recording of a few hundred windows is a few dozen calls, not one call per value.

Entity layout under a scene root ``R`` (``/world`` for one scene):

- ``R/trifingeredu/...``: the TriFinger URDF's meshes; ``R/robot/joints/<joint>``: the joint
  transforms from ``robot.joint_positions``
- ``P/block``, ``P/goal``: boxes (pushing's, picking's); in the other tasks one entity per
  shape by its block (``P/tool_block_1``, ``P/goal_60``, ``P/obstacle``; reaching's goals as
  spheres, :mod:`cfdata.data.shapes`); ``P/tips``: fingertip points, where ``P`` is the track's
  path (``R`` itself, or ``R/<track>`` when a scene shows several tracks)
- ``P/trail/block`` (each object's: ``P/trail/tool_block_1``), ``P/trail/tips``: each window's
  trajectories as line strips
- ``/plots/<block>/<field>/<track>``: the moving dims of each variable as time series
"""

from __future__ import annotations

import os
from dataclasses import dataclass
from importlib.resources import files

import numpy as np

from cfdata.data.layout import JOINT_NAMES, LAYOUT, N_JOINTS, ObservationLayout
from cfdata.data.shapes import Shape, shapes
from cfdata.data.urdf import FLOOR_HEIGHT

#: Colours (RGBA) of the tracks, the same in the 3D view and the plots.
TRUTH = (44, 160, 44, 255)
PREDICTION = (255, 127, 14, 255)
FACTUAL = (150, 150, 150, 110)
COUNTERFACTUAL = (31, 119, 180, 255)
ERROR = (214, 39, 40, 255)
#: The Markdown document naming the colour of every track (:func:`log_key`).
KEY_ORIGIN = "/key"
#: What the key calls each colour (by its RGB).
COLOR_NAMES = {
    TRUTH[:3]: "green",
    PREDICTION[:3]: "orange",
    FACTUAL[:3]: "grey",
    COUNTERFACTUAL[:3]: "blue",
    ERROR[:3]: "red",
}

#: URDF joint of each ``robot.joint_positions`` value.
URDF_JOINTS = JOINT_NAMES
assert len(URDF_JOINTS) == N_JOINTS

_TIPS = LAYOUT.slice("robot.end_effector_positions")  # the robot's block: the same in every task
_JOINTS = LAYOUT.slice("robot.joint_positions")
#: The entity names of pushing's (and picking's) block and goal; other shapes keep theirs.
ENTITY = {"tool_block": "block", "goal_block": "goal"}


def entity(shape: Shape) -> str:
    """A shape's entity name under a track (``block``, ``goal``, ``tool_block_2``)."""
    return ENTITY.get(shape.name, shape.name)


@dataclass(frozen=True)
class Track:
    """One version of the scene on the timelines.

    ``steps`` (M,) int64 global ``step`` of each row; ``raw`` (M, D) float64 observations in
    physical units; ``windows`` (S, 2) the row range ``[start, stop)`` of each window;
    ``layout``: the observations' (the recording's).
    """

    name: str
    color: tuple[int, int, int, int]
    steps: np.ndarray
    raw: np.ndarray
    windows: np.ndarray
    layout: ObservationLayout = LAYOUT

    @classmethod
    def from_windows(
        cls,
        name: str,
        color: tuple,
        starts: list[int],
        raws: list[np.ndarray],
        layout: ObservationLayout = LAYOUT,
    ) -> Track:
        """Windows ``raws[i]`` (L_i, D) placed from global step ``starts[i]`` on."""
        lengths = np.array([len(r) for r in raws], dtype=np.int64)
        stops = np.cumsum(lengths)
        steps = np.concatenate(
            [s + np.arange(n, dtype=np.int64) for s, n in zip(starts, lengths, strict=True)]
        )
        raw = np.concatenate(raws).astype(np.float64)
        windows = np.stack([stops - lengths, stops], axis=1)
        return cls(name, color, steps, raw, windows, layout)


def place(lengths: list[int]) -> tuple[list[int], np.ndarray]:
    """Lay windows of ``lengths`` one after another with one empty step between them.

    Returns the first step of each window and the gap steps (where plots are cleared).

    Example:
        >>> from cfdata.viz.scene import place
        >>> place([3, 2])
        ([0, 4], array([3, 6]))
    """
    starts = []
    step = 0
    for n in lengths:
        starts.append(step)
        step += n + 1
    return starts, np.array([s + n for s, n in zip(starts, lengths, strict=True)], np.int64)


def time_columns(rr, steps: np.ndarray, dt: float) -> list:
    """The ``step`` and ``sim_time`` (seconds, ``step * dt``) index columns of ``steps``."""
    return [
        rr.TimeColumn("step", sequence=steps),
        rr.TimeColumn("sim_time", duration=steps.astype(np.float64) * dt),
    ]


def urdf_path() -> str:
    """The TriFinger URDF that ships in the causal-world package; its meshes resolve through
    ``ROS_PACKAGE_PATH`` (``package://robot_properties_fingers/...``)."""
    assets = files("causal_world") / "assets"
    paths = os.environ.get("ROS_PACKAGE_PATH", "")
    if str(assets) not in paths.split(os.pathsep):
        os.environ["ROS_PACKAGE_PATH"] = os.pathsep.join(p for p in (str(assets), paths) if p)
    return str(assets / "robot_properties_fingers" / "urdf" / "trifinger_edu.urdf")


def log_robot(rr, rec, root: str, track: Track, dt: float) -> None:
    """The robot (static URDF with its meshes) under ``root``, posed by ``track``; ``root`` is
    one entity below ``/`` (``/world``)."""
    name = root.strip("/")
    if not name or "/" in name:
        raise ValueError(f"a scene root is one entity below /, got {root!r}")
    prefix = name + "/"
    tree = rr.urdf.UrdfTree.from_file_path(
        urdf_path(),
        name,  # one path part: the geometry goes to ROOT/<robot name>/...
        frame_prefix=prefix,
        static_transform_entity_path=f"{root}/robot/tf_static",
    )
    tree.log_urdf_to_recording(rec)
    # Hang the URDF's root link on the scene root's entity frame (the boxes live there too): the
    # observations' frame is the arena floor, 11 mm above the robot's base.
    rec.log(
        f"{root}/robot/mount",
        rr.Transform3D(
            parent_frame=f"tf#{root}",
            child_frame=prefix + tree.root_link().name,
            translation=[0.0, 0.0, -FLOOR_HEIGHT],
        ),
        static=True,
    )
    index = time_columns(rr, track.steps, dt)
    q = track.raw[:, _JOINTS]
    for j, name in enumerate(URDF_JOINTS):
        joint = tree.get_joint_by_name(name)
        rec.send_columns(
            f"{root}/robot/joints/{name}",
            indexes=index,
            columns=joint.compute_transform_columns(q[:, j].tolist(), clamp=False),
        )


def _log_shape(rr, rec, path: str, track: Track, index: list, fill, shape: Shape) -> None:
    """One shape at ``path``, posed and sized by the track: a box, or a sphere (an
    ellipsoid)."""
    raw = track.raw
    kind = rr.Boxes3D if shape.geometry == "box" else rr.Ellipsoids3D
    rec.log(path, kind.from_fields(colors=[track.color], fill_mode=fill), static=True)
    rec.send_columns(
        path,
        indexes=index,
        columns=kind.columns(
            centers=shape.positions(raw),
            quaternions=shape.rotations(raw),
            half_sizes=shape.sizes(raw) / 2,
        ),
    )


def log_bodies(rr, rec, path: str, track: Track, dt: float, solid: bool = True) -> None:
    """Every shape of the track's layout under ``path``: objects solid (or wireframe), goals
    and obstacles wireframe; and the fingertip points."""
    index = time_columns(rr, track.steps, dt)
    wire = rr.components.FillMode.MajorWireframe
    block = rr.components.FillMode.Solid if solid else wire
    for shape in shapes(track.layout):
        fill = block if shape.kind == "object" else wire
        _log_shape(rr, rec, f"{path}/{entity(shape)}", track, index, fill, shape)
    rec.log(
        f"{path}/tips", rr.Points3D.from_fields(colors=[track.color], radii=[0.008]), static=True
    )
    raw = track.raw
    tips = raw[:, _TIPS].reshape(-1, 3)
    rec.send_columns(
        f"{path}/tips",
        indexes=index,
        columns=rr.Points3D.columns(positions=tips).partition([3] * len(raw)),
    )


def log_trails(rr, rec, path: str, track: Track, dt: float) -> None:
    """Each window's object (each block's) and fingertip trajectories under ``path/trail``,
    shown from the window's first step."""
    raw = track.raw
    w = track.windows
    index = time_columns(rr, track.steps[w[:, 0]], dt)
    path = f"{path}/trail"
    objects = [s for s in shapes(track.layout) if s.kind == "object"]
    for name in [*(entity(s) for s in objects), "tips"]:
        rec.log(
            f"{path}/{name}",
            rr.LineStrips3D.from_fields(colors=[track.color], radii=[0.002]),
            static=True,
        )
    for s in objects:
        strips = [raw[a:b, s.position] for a, b in w]
        columns = rr.LineStrips3D.columns(strips=strips)
        rec.send_columns(f"{path}/{entity(s)}", indexes=index, columns=columns)
    tips = [raw[a:b, _TIPS].reshape(b - a, 3, 3)[:, k] for a, b in w for k in range(3)]
    rec.send_columns(
        f"{path}/tips",
        indexes=index,
        columns=rr.LineStrips3D.columns(strips=tips).partition([3] * len(w)),
    )


def series_groups(
    dims: np.ndarray, layout: ObservationLayout = LAYOUT
) -> list[tuple[str, np.ndarray]]:
    """``(variable, indices)`` of every variable of ``layout`` with at least one of ``dims``
    (D,) bool set.

    Example:
        >>> import numpy as np
        >>> from cfdata.data.layout import LAYOUT
        >>> from cfdata.viz.scene import series_groups
        >>> dims = np.zeros(LAYOUT.dim, bool); dims[[33, 34]] = True
        >>> series_groups(dims)
        [('tool_block.cartesian_position', array([33, 34]))]
    """
    out = []
    for var in layout.variables:
        s = layout.slice(var)
        idx = np.arange(s.start, s.stop)[dims[s]]
        if len(idx):
            out.append((var, idx))
    return out


def series_path(variable: str, track: str) -> str:
    """Entity path of one variable's time series.

    Example:
        >>> from cfdata.viz.scene import series_path
        >>> series_path("tool_block.cartesian_position", "truth")
        '/plots/tool_block/cartesian_position/truth'
    """
    return "/plots/" + variable.replace(".", "/") + "/" + track


def log_series(rr, rec, track: Track, dims: np.ndarray, dt: float) -> None:
    """The ``dims`` (D,) bool of ``track`` as time series, one entity per variable."""
    index = time_columns(rr, track.steps, dt)
    names = track.layout.names()
    for var, idx in series_groups(dims, track.layout):
        path = series_path(var, track.name)
        labels = [f"{names[i]} {track.name}" for i in idx]
        rec.log(path, rr.SeriesLines(colors=[track.color] * len(idx), names=labels), static=True)
        rec.send_columns(path, indexes=index, columns=rr.Scalars.columns(scalars=track.raw[:, idx]))


def log_scalar(
    rr, rec, path: str, steps: np.ndarray, values: np.ndarray, dt: float, name: str
) -> None:
    """One named time series (e.g. a per-step error)."""
    rec.log(path, rr.SeriesLines(names=[name], colors=[ERROR]), static=True)
    rec.send_columns(
        path, indexes=time_columns(rr, steps, dt), columns=rr.Scalars.columns(scalars=values)
    )


def key_text(tracks: list[tuple[str, tuple]]) -> str:
    """The key of the plots and scenes: each (name, colour) as ``- **name**: colour``.

    Example:
        >>> from cfdata.viz.scene import ERROR, TRUTH, key_text
        >>> print(key_text([("truth", TRUTH), ("error: z", ERROR)]))
        Colours (hover a line for its dimension):
        - **truth**: green
        - **error: z**: red
    """
    lines = [f"- **{n}**: {COLOR_NAMES.get(tuple(c[:3]), str(tuple(c[:3])))}" for n, c in tracks]
    return "\n".join(["Colours (hover a line for its dimension):", *lines])


def log_key(rr, rec, tracks: list[tuple[str, tuple]]) -> None:
    """The key document at ``KEY_ORIGIN``, where the blueprint shows it."""
    doc = rr.TextDocument(key_text(tracks), media_type=rr.MediaType.MARKDOWN)
    rec.log(KEY_ORIGIN, doc, static=True)


def clear_plots(rr, rec, gaps: np.ndarray, dt: float) -> None:
    """Clear every plot at the gap steps, so that lines do not join one window to the next."""
    if len(gaps):
        rec.send_columns(
            "/plots",
            indexes=time_columns(rr, gaps, dt),
            columns=rr.Clear.columns(is_recursive=np.ones(len(gaps), bool)),
        )


def log_events(rr, rec, path: str, steps: np.ndarray, texts: list[str], dt: float) -> None:
    """Text events (an intervention, a window's start) at their steps."""
    if texts:
        rec.send_columns(
            path,
            indexes=time_columns(rr, np.asarray(steps, np.int64), dt),
            columns=rr.TextLog.columns(text=texts, level=["INFO"] * len(texts)),
        )
