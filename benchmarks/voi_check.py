"""The value-of-information check before any RL (``cftrain.voi``), for pushing and picking.

    python benchmarks/voi_check.py --out runs/robust/voi.json

Bins of block mass x floor friction over the training ranges, the pretrained actor with its
joint-position error scaled by each gain, the same seeded episodes for every gain. Prints the
table and the cross-validated VoI with a 95% interval.
"""

from __future__ import annotations

import argparse
import json
import time
from pathlib import Path

import torch

from cftrain.voi import bins, value_of_information


def main() -> None:
    ap = argparse.ArgumentParser()
    ap.add_argument("--tasks", nargs="+", default=["pushing", "picking"])
    ap.add_argument("--mass", nargs="+", type=float, default=[0.015, 0.1, 0.25, 0.4])
    ap.add_argument("--friction", nargs="+", type=float, default=[0.3, 0.75, 1.2])
    ap.add_argument("--gains", nargs="+", type=float, default=[0.75, 1.0, 1.5, 2.0, 3.0])
    ap.add_argument("--episodes", type=int, default=6)
    ap.add_argument("--seed", type=int, default=0)
    ap.add_argument("--out", type=Path, default=Path("runs/robust/voi.json"))
    args = ap.parse_args()
    torch.set_num_threads(1)
    results = {}
    for task in args.tasks:
        t0 = time.perf_counter()
        r = value_of_information(
            task, bins(args.mass, args.friction), args.gains, args.episodes, args.seed
        )
        r["seconds"] = time.perf_counter() - t0
        results[task] = r
        print(f"\n{task}: full-integrated fractional success, {args.episodes} episodes per cell")
        print("bin".ljust(22) + "".join(f"g={g:<6g}" for g in args.gains) + "best")
        for name, row, best in zip(r["bins"], r["scores"], r["best_gain_per_bin"], strict=True):
            print(name.ljust(22) + "".join(f"{v:<8.3f}" for v in row) + f"{best:g}")
        lo, hi = r["voi_ci95"]
        print(
            f"VoI (cross-validated) {r['voi']:+.3f} [{lo:+.3f}, {hi:+.3f}]; in-sample "
            f"{r['voi_in_sample']:.3f}; best single gain {r['best_global_gain']:g} "
            f"({r['seconds']:.0f} s)"
        )
    args.out.parent.mkdir(parents=True, exist_ok=True)
    args.out.write_text(json.dumps(results, indent=2))


if __name__ == "__main__":
    main()
