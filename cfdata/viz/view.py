"""``cfdata view``: recorded episodes in Rerun, factual and counterfactual side by side.

A recording with triplets shows, per triplet, the factual window AB in ``/factual`` and the
counterfactual window (C, then D) in ``/counterfactual``, on the same steps. A plain recording
shows its episodes in ``/episode``.
"""

from __future__ import annotations

from dataclasses import dataclass
from pathlib import Path

import numpy as np

from cfdata.format.denormalise import Denormaliser
from cfdata.format.reader import open_complete
from cfdata.viz import blueprint, rrd, scene
from cfdata.viz.config import ViewConfig

#: A value whose range within a window exceeds this is plotted as moving.
MOVING_EPS = 1e-6


@dataclass(frozen=True)
class ViewResult:
    out: Path
    windows: int
    steps: int  # on the ``step`` timeline, the gaps between windows included


def changing_dims(windows: list[np.ndarray]) -> np.ndarray:
    """(D,) bool: values that change within some window (each (L, D))."""
    return np.logical_or.reduce([np.ptp(w, axis=0) > MOVING_EPS for w in windows if len(w) > 1])


def _triplet_scenes(chosen: list) -> tuple[dict, list[int], np.ndarray, list]:
    """Factual AB and counterfactual (C, D) windows of each triplet, on the same steps."""
    scenes = {
        "factual": [t.ab for t in chosen],
        "counterfactual": [np.concatenate([t.c[None], t.d]) for t in chosen],
    }
    starts, gaps = scene.place([max(len(t.ab), len(t.d) + 1) for t in chosen])
    events = [(s, rrd.describe_triplet(t)) for s, t in zip(starts, chosen, strict=True)]
    return scenes, starts, gaps, events


def _episode_scenes(chosen: list) -> tuple[dict, list[int], np.ndarray, list]:
    """Plain episodes one after another, their interventions at the steps they happened."""
    starts, gaps = scene.place([len(ep.observations) for ep in chosen])
    events = [
        (s + ev.episode_step, f"episode {ep.episode}: {rrd.describe(ev)}")
        for s, ep in zip(starts, chosen, strict=True)
        for ev in ep.interventions
    ]
    return {"episode": [ep.observations for ep in chosen]}, starts, gaps, events


#: Colour of each scene's track.
COLORS = {
    "factual": scene.FACTUAL[:3] + (255,),
    "counterfactual": scene.COUNTERFACTUAL,
    "episode": scene.TRUTH,
}


def view(cfg: ViewConfig) -> ViewResult:
    """Write ``cfg.output`` (.rrd) showing the chosen triplets (or plain episodes) of
    ``cfg.file``."""
    cfg = cfg.validate()
    path, out, triplets, limit, force, seed = (
        cfg.file,
        cfg.output,
        cfg.triplets,
        cfg.limit,
        cfg.force,
        cfg.seed,
    )
    recording = open_complete(path, cfg.allow_incomplete)
    denorm = Denormaliser.from_header(recording.header)
    dt = rrd.step_period(recording)
    items = list(recording.triplets())
    if items:
        picked = rrd.pick(len(items), triplets, limit, "triplet", path, seed)
        scenes, starts, gaps, events = _triplet_scenes([items[i] for i in picked])
    else:
        items = list(recording.episodes())
        picked = rrd.pick(len(items), triplets, limit, "episode", path, seed)
        scenes, starts, gaps, events = _episode_scenes([items[i] for i in picked])
    dims = changing_dims([w for ws in scenes.values() for w in ws])
    lay = recording.layout
    plots = [var.replace(".", "/") for var, _ in scene.series_groups(dims, lay)]
    window = int(max(np.diff(starts, append=gaps[-1] + 1)))
    roots = [(f"/{name}", name) for name in scenes]

    def layout(rrb):
        return blueprint.blueprint(rrb, roots, plots, window, lay)

    rid = rrd.recording_id("view", str(path), picked)
    with rrd.rrd_stream(out, rid, layout, force) as (rr, rec):
        for name, raws in scenes.items():
            windows = [denorm(w) for w in raws]
            track = scene.Track.from_windows(name, COLORS[name], starts, windows, lay)
            root = f"/{name}"
            scene.log_robot(rr, rec, root, track, dt)
            scene.log_bodies(rr, rec, root, track, dt)
            scene.log_trails(rr, rec, root, track, dt)
            scene.log_series(rr, rec, track, dims, dt)
        scene.clear_plots(rr, rec, gaps, dt)
        scene.log_events(rr, rec, "/events", [s for s, _ in events], [e for _, e in events], dt)
        scene.log_key(rr, rec, [(name, COLORS[name]) for name in scenes])
    return ViewResult(Path(out), len(starts), int(gaps[-1]))
