"""``cfmodels viz``: a CF model's counterfactual predictions against the recorded truth, in Rerun.

Per triplet, on the same steps of the ``step`` and ``sim_time`` timelines: the recorded C and D
(``/world/truth``, green, the robot posed by its joints), the model's rollout from C with U
inferred from AB (``/world/prediction``, orange) and the factual window AB (``/world/factual``,
faded). The plots show every dim the model predicts (truth against prediction) and the per-step
error; the intervention that made C is a text event at the triplet's first step.
"""

from __future__ import annotations

import json
from dataclasses import dataclass
from pathlib import Path

import numpy as np

from cfdata.base.errors import ConfigError
from cfdata.base.outputs import check_file
from cfdata.data.shapes import tracked
from cfdata.format.denormalise import Denormaliser
from cfdata.format.reader import open_complete
from cfdata.viz import blueprint, rrd, scene
from cfmodels import checkpoint, predict
from cfmodels.errors import DatasetError
from cfmodels.plot import plot_trajectories
from cfmodels.viz_config import VizConfig

#: The two per-step error plots: z-unit MSE over the predicted dims, block distance in metres.
ERROR_PLOTS = ("error/z", "error/block_m")


@dataclass(frozen=True)
class Predictions:
    """Selected triplets of one recording with a model's rollouts, in observation units.

    ``truth`` and ``prediction`` (N, T, D): C followed by D, and C followed by the rollout;
    ``factual`` (N, T, D): AB; ``indices`` (N,) the triplets' positions in the recording;
    ``error_z`` (N, T-1): mean squared error over the predicted dims in the model's units,
    ``units`` (z-units for a normalising preset such as ``default``, else observation units).
    """

    indices: list[int]
    labels: list[str]
    truth: np.ndarray
    prediction: np.ndarray
    factual: np.ndarray
    error_z: np.ndarray
    dims: np.ndarray
    units: str


def predictions(
    model_dir: Path,
    path: Path,
    wanted: list[int] | None = None,
    limit: int = 100,
    seed: int | None = None,
    allow_incomplete: bool = False,
) -> tuple[Predictions, object]:
    """The model's rollouts for the chosen triplets of ``path`` (and the opened recording)."""
    loaded = checkpoint.load_model(model_dir)
    recording = open_complete(path, allow_incomplete)
    checkpoint.check_layout(loaded, json.dumps(recording.header.observation_layout))
    triplets = list(recording.triplets())
    if not triplets:
        raise DatasetError(
            f"{path}: no triplets to predict (a {recording.mode} recording); "
            "record one with `cfdata record` in counterfactual or paper mode"
        )
    chosen = rrd.pick(len(triplets), wanted, limit, "triplet", path, seed)
    ts = [triplets[i] for i in chosen]
    if len({len(t.ab) for t in ts}) > 1 or len({len(t.d) for t in ts}) > 1:
        raise DatasetError(f"{path}: the chosen triplets have different horizons")
    checkpoint.check_horizon(loaded, len(ts[0].ab))
    ab = np.stack([t.ab for t in ts]).astype(np.float32)
    c = np.stack([t.c for t in ts]).astype(np.float32)
    d = np.stack([t.d for t in ts]).astype(np.float32)
    model = loaded.model
    u = predict.infer_u(model, ab)
    pred = predict.rollout(model, c, u, d.shape[1])
    dims = (
        model.moving.cpu().numpy()
        if loaded.config.model.moving_only
        else np.ones(model.layout.dim, bool)
    )
    std = model.std.cpu().numpy()
    err = (((pred - d) / std)[..., dims] ** 2).mean(axis=-1)
    labels = [rrd.describe_triplet(t) for t in ts]
    return (
        Predictions(
            indices=chosen,
            labels=labels,
            truth=np.concatenate([c[:, None], d], axis=1),
            prediction=np.concatenate([c[:, None], pred], axis=1),
            factual=ab,
            error_z=err,
            dims=dims,
            units="z-units" if loaded.config.model.normalise else "observation units",
        ),
        recording,
    )


@dataclass(frozen=True)
class VizResult:
    out: Path
    png: Path | None
    triplets: int
    mean_error_z: float
    units: str


def viz(cfg: VizConfig) -> VizResult:
    """Write ``cfg.output`` (.rrd) and, unless ``cfg.no_png``, the trajectory figure."""
    cfg.validate()
    if cfg.model is None:
        raise ConfigError("--model is required: a folder made by `cfmodels fit`")
    model_dir = cfg.model
    path = cfg.file
    out = cfg.output
    png = cfg.figure
    force = cfg.force
    check_file(out, force, ".rrd")  # both outputs before any work
    if png is not None:
        check_file(png, force, ".png")
    p, recording = predictions(
        model_dir, path, cfg.triplets, cfg.limit, cfg.seed, cfg.allow_incomplete
    )
    denorm = Denormaliser.from_header(recording.header)
    dt = rrd.step_period(recording)
    starts, gaps = scene.place([p.truth.shape[1]] * len(p.indices))
    lay = recording.layout
    tracks = [
        scene.Track.from_windows(name, color, starts, [denorm(w) for w in windows], lay)
        for name, color, windows in (
            ("truth", scene.TRUTH, p.truth),
            ("prediction", scene.PREDICTION, p.prediction),
            ("factual", scene.FACTUAL, p.factual),
        )
    ]
    plots = [v.replace(".", "/") for v, _ in scene.series_groups(p.dims, lay)]
    plots += list(ERROR_PLOTS)
    window = p.truth.shape[1] + 1
    rid = rrd.recording_id("viz", str(model_dir), str(path), p.indices)

    def layout(rrb):
        return blueprint.blueprint(rrb, [("/world", "counterfactual")], plots, window, lay)

    with rrd.rrd_stream(out, rid, layout, force) as (rr, rec):
        _log(rr, rec, p, tracks, starts, gaps, dt)
    if png is not None:
        n = len(starts)
        truth, prediction, factual = (t.raw.reshape(n, -1, lay.dim) for t in tracks)
        plot_trajectories(truth, prediction, factual, p.indices, png, lay)
    return VizResult(Path(out), png, len(p.indices), float(p.error_z.mean()), p.units)


def _log(rr, rec, p, tracks: list, starts, gaps, dt: float) -> None:
    """The scene, trails, series, errors, events and key of the truth, prediction and factual
    tracks (each window placed at ``starts`` on the timeline, ``gaps`` between them)."""
    truth, prediction, _ = tracks
    scene.log_robot(rr, rec, "/world", truth, dt)
    for track in tracks:
        base = f"/world/{track.name}"
        scene.log_bodies(rr, rec, base, track, dt, solid=track.name != "factual")
        scene.log_trails(rr, rec, base, track, dt)
    for track in (truth, prediction):
        scene.log_series(rr, rec, track, p.dims, dt)
    steps = truth.steps.reshape(len(starts), -1)[:, 1:].ravel()
    z, metres = (f"/plots/{g}" for g in ERROR_PLOTS)
    scene.log_scalar(
        rr, rec, z, steps, p.error_z.ravel(), dt, f"MSE of the predicted dims ({p.units})"
    )
    things = tracked(truth.layout)
    gap = prediction.raw - truth.raw
    dist = np.mean([np.linalg.norm(gap[:, s], axis=-1) for _, s in things], axis=0)
    dist = dist.reshape(len(starts), -1)[:, 1:]
    what = "block" if things[0][0] == "tool_block" else ", ".join(n for n, _ in things)
    mean = " (mean)" if len(things) > 1 else ""
    scene.log_scalar(rr, rec, metres, steps, dist.ravel(), dt, f"{what} position error{mean} (m)")
    scene.clear_plots(rr, rec, gaps, dt)
    scene.log_events(rr, rec, "/events", starts, p.labels, dt)
    key = [(t.name, t.color) for t in tracks] + [("errors", scene.ERROR)]
    scene.log_key(rr, rec, key)
