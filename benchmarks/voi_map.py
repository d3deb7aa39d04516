"""The value-of-information map before any learning (``cftrain.voi``), pushing and picking.

    python benchmarks/voi_map.py                       # about 40 min on 2 cores
    python benchmarks/voi_map.py --quick               # a smoke run, a minute

A 3 x 3 grid of block mass x floor friction per task; in each cell every knob value of
``cftrain.knobs``, the pretrained actor and the do-nothing floor on the same seeded episodes,
scored over the task's horizon. Each cell is kept in ``OUT/cells/TASK/CELL.json`` as it
finishes, so a killed run resumes where it stopped. Writes ``OUT/voi.json`` and ``OUT/voi.md``.
"""

from __future__ import annotations

import argparse
import json
import time
from concurrent.futures import ProcessPoolExecutor, as_completed
from pathlib import Path

import numpy as np

from cfdata.base import jsonfile
from cftrain.confounder_eval import episode_seeds
from cftrain.voi import Grid, actor_key, knob_voi, score_cell

#: task -> (grid, horizon in steps, knob -> values). Pushing: the training ranges (mass
#: 0.015-0.4 kg, friction 0.3-1.2), 300 steps (the push is over by then). Picking: the masses
#: where its success falls from about 0.9 to 0.1, the whole 834-step episode (it must lift).
SETTINGS = {
    "pushing": (
        Grid((0.015, 0.1, 0.25, 0.4), (0.3, 0.6, 0.9, 1.2)),
        300,
        {
            "strike": [0.5, 1.0, 1.5, 2.0, 3.0],
            "gain": [0.5, 1.0, 1.5, 2.0, 3.0],
            "scale": [0.8, 0.9, 1.0, 1.1, 1.2],
        },
    ),
    "picking": (
        Grid((0.015, 0.05, 0.09, 0.13), (0.3, 0.6, 0.9, 1.2)),
        834,
        {"gain": [0.5, 1.0, 1.5, 2.0, 3.0], "scale": [0.8, 0.9, 1.0, 1.1, 1.2]},
    ),
}


def _cell_job(task: str, index: int, episodes: int, seed: int, path: str, quick: bool) -> str:
    from threadpoolctl import threadpool_limits

    grid, horizon, knobs = SETTINGS[task]
    if quick:
        horizon, knobs = 40, {k: [1.0, 2.0] for k in knobs}
    protocol = grid.protocols()[index]
    t0 = time.perf_counter()
    with threadpool_limits(1):
        out = score_cell(task, protocol, episode_seeds(seed, index, episodes), knobs, horizon)
    out.update(cell=protocol.name, horizon=horizon, knobs=knobs, seconds=time.perf_counter() - t0)
    Path(path).parent.mkdir(parents=True, exist_ok=True)
    jsonfile.write(Path(path), out)
    return path


def analyse(task: str, cells: list[dict], seed: int) -> dict:
    grid, _, _ = SETTINGS[task]
    knobs = cells[0]["knobs"]
    result = {
        "grid": {"mass": grid.mass, "friction": grid.friction},
        "cells": [c["cell"] for c in cells],
        "horizon": cells[0]["horizon"],
        "episodes": len(cells[0]["seeds"]),
        "hold": [float(np.mean(c["scores"]["hold"])) for c in cells],
        "pretrained": [float(np.mean(c["scores"]["pretrained"])) for c in cells],
        "knobs": {},
    }
    for kind, values in knobs.items():
        scores = np.array(
            [[c["scores"][actor_key(kind, v)] for v in values] for c in cells]
        )  # (C, K, E)
        result["knobs"][kind] = knob_voi(values, scores, grid, seed)
    return result


def markdown(results: dict) -> str:
    lines = []
    for task, r in results.items():
        lines += [
            f"### {task}: {r['episodes']} paired episodes per cell, {r['horizon']} steps",
            "",
            "Mean full-integrated fractional success; best value per cell in bold.",
            "",
        ]
        for kind, k in r["knobs"].items():
            head = "| cell | hold (floor) | " + " | ".join(f"{kind}={v:g}" for v in k["values"])
            lines += [head + " |", "|---|---|" + "---|" * len(k["values"])]
            for c, name in enumerate(r["cells"]):
                row = k["means"][c]
                best = int(np.argmax(row))
                cells = [f"**{v:.3f}**" if i == best else f"{v:.3f}" for i, v in enumerate(row)]
                lines.append(f"| {name} | {r['hold'][c]:.3f} | " + " | ".join(cells) + " |")
            lo, hi = k["ci95"]
            mono = [a for a, ok in k["monotone"].items() if ok] or ["neither"]
            lines += [
                "",
                f"{kind}: VoI (cross-validated) {k['voi']:+.3f} [{lo:+.3f}, {hi:+.3f}] (95%, "
                f"bootstrap over paired episodes); in-sample {k['in_sample']:+.3f}; best single "
                f"value {k['best_single']:g}; best value monotone in: {', '.join(mono)}; "
                f"**{'has value' if k['has_value'] else 'no value'}**.",
                "",
            ]
    return "\n".join(lines)


def main() -> None:
    ap = argparse.ArgumentParser()
    ap.add_argument("--tasks", nargs="+", default=list(SETTINGS), choices=list(SETTINGS))
    ap.add_argument("--episodes", type=int, default=20, help="paired episodes per cell")
    ap.add_argument("--seed", type=int, default=0)
    ap.add_argument("--workers", type=int, default=2)
    ap.add_argument("--out", type=Path, default=None, help="default runs/voi (--quick: -quick)")
    ap.add_argument("--quick", action="store_true", help="4 episodes, 40 steps, 2 values")
    args = ap.parse_args()
    if args.quick:
        args.episodes = 4
    out = args.out or Path("runs/voi-quick" if args.quick else "runs/voi")
    jobs = {}
    for task in args.tasks:
        for index, protocol in enumerate(SETTINGS[task][0].protocols()):
            path = out / "cells" / task / f"{protocol.name}.json"
            if not path.is_file():
                jobs[str(path)] = (task, index)
    t0 = time.perf_counter()
    with ProcessPoolExecutor(args.workers) as pool:
        futures = [
            pool.submit(_cell_job, task, i, args.episodes, args.seed, path, args.quick)
            for path, (task, i) in jobs.items()
        ]
        for n, f in enumerate(as_completed(futures), 1):
            print(f"[{n}/{len(futures)}] {f.result()} ({time.perf_counter() - t0:.0f} s)")
    results = {}
    for task in args.tasks:
        names = [p.name for p in SETTINGS[task][0].protocols()]
        cells = [jsonfile.read(out / "cells" / task / f"{n}.json") for n in names]
        wanted = episode_seeds(args.seed, 0, args.episodes)
        if any(len(c["seeds"]) != args.episodes for c in cells) or cells[0]["seeds"] != wanted:
            raise SystemExit(f"{out}: cells of other settings (episodes, seed); use another --out")
        results[task] = analyse(task, cells, args.seed)
    jsonfile.write(out / "voi.json", results)
    (out / "voi.md").write_text(markdown(results))
    print(markdown(results))
    print(json.dumps({t: {k: v["voi"] for k, v in r["knobs"].items()} for t, r in results.items()}))


if __name__ == "__main__":
    main()
