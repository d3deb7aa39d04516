"""Rerun export speed (run by hand: python benchmarks/bench_viz.py [--triplets N]).

Records N counterfactual triplets (T = 30), fits a CF model for one epoch (its quality does not
matter here), then times ``cfmodels viz`` of all N triplets into an .rrd (everything: robot,
boxes, trails, series, events, blueprint). Also times the time series alone logged in bulk
(one ``send_columns`` per entity, as the views do) against one ``log`` call per step and entity.
"""

from __future__ import annotations

import argparse
import json
import sys
import tempfile
import time
from pathlib import Path

import numpy as np

sys.path.insert(0, str(Path(__file__).parent))
from common import best_of  # noqa: E402

from cfdata.recording.config import RecordConfig  # noqa: E402
from cfdata.recording.recorder import record  # noqa: E402
from cfdata.viz import require_rerun, scene  # noqa: E402
from cfmodels.config import preset  # noqa: E402
from cfmodels.fitting import fit  # noqa: E402
from cfmodels.viz import predictions, viz  # noqa: E402
from cfmodels.viz_config import VizConfig  # noqa: E402


def per_step_series(rr, rec, track: scene.Track, dims: np.ndarray, dt: float) -> None:
    groups = scene.series_groups(dims)
    for row, step in enumerate(track.steps.tolist()):
        rec.set_time("step", sequence=step)
        rec.set_time("sim_time", duration=step * dt)
        for var, idx in groups:
            rec.log(scene.series_path(var, track.name), rr.Scalars(track.raw[row, idx]))


def main() -> None:
    ap = argparse.ArgumentParser()
    ap.add_argument("--triplets", type=int, default=300)
    args = ap.parse_args()
    rr = require_rerun()
    with tempfile.TemporaryDirectory() as tmp:
        tmp = Path(tmp)
        files = record(RecordConfig(count=args.triplets, seed=5, workers=2, out=tmp / "v.mcap"))
        model = fit(files, preset("default", epochs=1, holdout="none"), tmp / "m").out
        out = tmp / "v.rrd"
        total = best_of(
            lambda: viz(
                VizConfig(file=files[0], out=out, model=model, limit=args.triplets, force=True)
            ),
            repeats=2,
        )
        p, _ = predictions(model, files[0], limit=args.triplets)
        starts, _ = scene.place([p.truth.shape[1]] * len(p.indices))
        tracks = [
            scene.Track.from_windows(n, scene.TRUTH, starts, list(w))
            for n, w in (("truth", p.truth), ("prediction", p.prediction))
        ]

        def series(fn) -> float:
            rec = rr.RecordingStream("bench", recording_id="bench")
            rec.save(tmp / "s.rrd")
            t = time.perf_counter()
            for track in tracks:
                fn(rr, rec, track, p.dims, 0.004)
            rec.flush()
            elapsed = time.perf_counter() - t
            rec.disconnect()
            return elapsed

        bulk = min(series(scene.log_series) for _ in range(2))
        loop = min(series(per_step_series) for _ in range(2))
        steps = int(len(tracks[0].steps))
        result = {
            "triplets": args.triplets,
            "viz_seconds": round(total, 2),
            "rrd_mb": round(out.stat().st_size / 1e6, 1),
            "series_values": int(steps * p.dims.sum() * 2),
            "series_bulk_s": round(bulk, 3),
            "series_per_step_s": round(loop, 3),
            "bulk_speedup": round(loop / bulk, 1),
        }
    print(json.dumps(result, indent=2))


if __name__ == "__main__":
    main()
