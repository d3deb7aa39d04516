"""``cfdata view``: recorded episodes in Rerun, factual and counterfactual side by side.

A recording with triplets shows, per triplet, the factual window AB in ``/factual`` and the
counterfactual window (C, then D) in ``/counterfactual``, on the same steps. A plain recording
shows its episodes in ``/episode``.
"""

from __future__ import annotations

import hashlib
from dataclasses import dataclass
from pathlib import Path

import numpy as np

from cfdata.reader import open_recording
from cfdata.viz import blueprint, rrd, scene
from cfdata.writer import Denormaliser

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


def step_period(recording) -> float:
    """Seconds between two recorded steps (from the first episode)."""
    for ep in recording.episodes():
        if len(ep.times) > 1:
            return float(ep.times[1] - ep.times[0])
    return 1.0


def recording_id(*parts: object) -> str:
    return hashlib.blake2b(repr(parts).encode(), digest_size=8).hexdigest()


def view(
    path: Path,
    out: Path,
    triplets: list[int] | None = None,
    limit: int = 100,
    force: bool = False,
    seed: int | None = None,
) -> ViewResult:
    """Write ``out`` (.rrd) showing the chosen triplets (or plain episodes) of ``path``."""
    rec_file = open_recording(path)
    denorm = Denormaliser.from_header(rec_file.header)
    dt = step_period(rec_file)
    all_triplets = list(rec_file.triplets())
    if all_triplets:
        chosen = [
            all_triplets[i]
            for i in rrd.pick(len(all_triplets), triplets, limit, "triplet", path, seed)
        ]
        scenes = {
            "factual": [t.ab for t in chosen],
            "counterfactual": [np.concatenate([t.c[None], t.d]) for t in chosen],
        }
        lengths = [max(len(t.ab), len(t.d) + 1) for t in chosen]
        starts, gaps = scene.place(lengths)
        events = [
            (
                s,
                f"triplet {t.index}: {rrd.describe(t.intervention) if t.intervention else 'C'}"
                f"; confounders {rrd.describe_confounders(t.confounders)}",
            )
            for s, t in zip(starts, chosen, strict=True)
        ]
    else:
        episodes = list(rec_file.episodes())
        chosen = [
            episodes[i] for i in rrd.pick(len(episodes), triplets, limit, "episode", path, seed)
        ]
        scenes = {"episode": [ep.observations for ep in chosen]}
        starts, gaps = scene.place([len(ep.observations) for ep in chosen])
        events = [
            (s + ev.episode_step, f"episode {ep.episode}: {rrd.describe(ev)}")
            for s, ep in zip(starts, chosen, strict=True)
            for ev in ep.interventions
        ]
    windows = [w for ws in scenes.values() for w in ws]
    dims = changing_dims(windows)
    plots = [var.replace(".", "/") for var, _ in scene.series_groups(dims)]
    window = int(max(np.diff(starts, append=gaps[-1] + 1)))
    colors = {
        "factual": scene.FACTUAL[:3] + (255,),
        "counterfactual": scene.COUNTERFACTUAL,
        "episode": scene.TRUTH,
    }
    roots = [(f"/{name}", name) for name in scenes]
    rid = recording_id("view", str(path), [int(s) for s in starts])
    with rrd.rrd_stream(
        out, rid, lambda rrb: blueprint.blueprint(rrb, roots, plots, window), force
    ) as (
        rr,
        rec,
    ):
        for name, raws in scenes.items():
            track = scene.Track.from_windows(name, colors[name], starts, [denorm(w) for w in raws])
            root = f"/{name}"
            scene.log_robot(rr, rec, root, track, dt)
            scene.log_bodies(rr, rec, root, track, dt)
            scene.log_trails(rr, rec, root, track, dt)
            scene.log_series(rr, rec, track, dims, dt)
        scene.clear_plots(rr, rec, gaps, dt)
        scene.log_events(rr, rec, "/events", [s for s, _ in events], [e for _, e in events], dt)
    return ViewResult(Path(out), len(starts), int(gaps[-1]) if len(gaps) else 0)
