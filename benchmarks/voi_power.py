"""The VoI instrument's power on the map's own noise: how often ``cftrain.analysis.voi.knob_voi``
says "has value" when a known VoI is planted on the real residuals of each knob's table.

    python benchmarks/voi_power.py                  # about 10 min on one core
    python benchmarks/voi_power.py --knobs effort --episodes 40 80 160

Reads ``docs/results/voi/cells.json`` and ``docs/results/voi/positive-kick/cells.json`` (written
by ``benchmarks/voi_map.py --export``). For every knob: its (cells, values, episodes) scores minus
each cell's and value's mean (``cftrain.analysis.voi.residuals``), then
``cftrain.analysis.voi.detection_rate`` at true VoIs of 0, 0.06 and 0.1
(``cftrain.analysis.voi.planted``: episodes resampled within cells, a bonus for one value per cell
that moves with mass), at each table's own episodes per cell. ``--episodes`` other than a
table's resamples its episodes with replacement to that many (the power a larger map would have
if its noise were the same). Prints one line per knob and episode count and writes ``OUT``
(JSON).
"""

from __future__ import annotations

import argparse
import sys
from pathlib import Path

import numpy as np

from cfdata.base import jsonfile
from cftrain.analysis.kick import kick_key
from cftrain.analysis.voi import actor_key, detection_rate, residuals
from cftrain.common.knobs import is_actor

sys.path.insert(0, str(Path(__file__).parent))
from voi_map import CONTROL, SETTINGS  # noqa: E402


def tables(folder: Path) -> dict:
    """(task, knob) -> scores (C, K, E) from the exported cells."""
    out = {}
    for task, s in SETTINGS.items():
        path = folder / ("positive-kick/cells.json" if task == CONTROL else "cells.json")
        cells = jsonfile.read(path).get(task) if task != CONTROL else jsonfile.read(path)
        if not cells:
            continue
        names = [p.name for p in s.grid.protocols()]
        for kind, values in s.knobs.items():
            if task == CONTROL:
                rows = [[cells[n][CONTROL]["scores"][kick_key(v)] for v in values] for n in names]
            elif all(kind in cells[n] for n in names):
                rows = [
                    [
                        cells[n]["reference" if is_actor(kind, v) else kind]["scores"][
                            actor_key(kind, v)
                        ]
                        for v in values
                    ]
                    for n in names
                ]
            else:
                continue
            out[(task, kind)] = np.array(rows)
    return out


def main() -> None:
    ap = argparse.ArgumentParser()
    ap.add_argument("--results", type=Path, default=Path("docs/results/voi"))
    ap.add_argument(
        "--episodes", type=int, nargs="+", default=None, help="default: each table's own"
    )
    ap.add_argument("--simulations", type=int, default=100)
    ap.add_argument("--knobs", nargs="+", default=None, help="only these knobs")
    ap.add_argument("--out", type=Path, default=Path("runs/voi/power.json"))
    args = ap.parse_args()
    rng = np.random.default_rng(0)
    result = []
    for (task, kind), scores in tables(args.results).items():
        if args.knobs and kind not in args.knobs:
            continue
        noise = residuals(scores)
        for e in args.episodes or [noise.shape[2]]:
            if e != noise.shape[2]:
                idx = rng.integers(noise.shape[2], size=(noise.shape[0], 1, e))
                noise_e = np.take_along_axis(noise, np.broadcast_to(idx, (*noise.shape[:2], e)), 2)
            else:
                noise_e = noise
            grid = SETTINGS[task].grid
            rates = {
                v: detection_rate(noise_e, v, grid, args.simulations) for v in (0.0, 0.06, 0.1)
            }
            row = {"task": task, "knob": kind, "episodes": e, "rates": rates}
            result.append(row)
            print(
                f"{task} {kind} {e} episodes: has value at VoI 0 / 0.06 / 0.1: "
                f"{rates[0.0]:.2f} / {rates[0.06]:.2f} / {rates[0.1]:.2f}",
                flush=True,
            )
    args.out.parent.mkdir(parents=True, exist_ok=True)
    jsonfile.write(args.out, result)


if __name__ == "__main__":
    main()
