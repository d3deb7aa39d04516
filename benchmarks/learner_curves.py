"""Equal learning on a short run (run by hand): SB3 SAC as ``cftrain sac`` runs it against SB3
with the cheaper update settings of ``bench_learner.py`` (a gradient step every 4 steps, 4 at a
time, batch 128), the same seeds, the real environment.

    python benchmarks/learner_curves.py [--steps 10000] [--seeds 0,1,2] [--out runs/learner]

Each run is ``cftrain sac --variant intervene --residual`` (the pretrained actor plus a learned
residual, so that the curves start where the robustness arms start), 300-step episodes, learning
from step 1000, one torch thread, two runs at a time on two cores. A finished run is skipped
(resumable). Prints, per setting: the learner's steps/s (wall time of the run, the warm-up
included), and the mean fractional success of the last 10 episodes of each seed with their mean
and spread; writes the same to OUT/summary.json.
"""

from __future__ import annotations

import argparse
import concurrent.futures as cf
import csv
import json
import statistics
import subprocess
import sys
import time
from pathlib import Path

SETTINGS = {
    "sb3": [],
    "sb3-cheap": ["--train-freq", "4", "--gradient-steps", "4", "--batch-size", "128"],
}
LAST = 10


def _run(out: Path, setting: str, seed: int, steps: int) -> dict:
    folder = out / f"{setting}-s{seed}"
    timing = folder / "wall_seconds.json"
    if timing.is_file():
        return json.loads(timing.read_text())
    cmd = [sys.executable, "-m", "cftrain", "sac", "--variant", "intervene", "--residual"]
    cmd += ["--steps", str(steps), "--seed", str(seed), "--episode-steps", "300"]
    cmd += ["--learning-starts", "1000", "--checkpoint-every", str(steps), "--threads", "1"]
    cmd += [*SETTINGS[setting], "--out", str(folder), "--force"]
    t = time.perf_counter()
    subprocess.run(cmd, check=True, capture_output=True)
    result = {"setting": setting, "seed": seed, "seconds": time.perf_counter() - t}
    timing.write_text(json.dumps(result))
    return result


def _last_success(folder: Path) -> float:
    """Mean fractional success of the run's last ``LAST`` episodes (its monitor file)."""
    lines = (folder / "monitor.csv").read_text().splitlines()
    rows = list(csv.DictReader(line for line in lines if not line.startswith("#")))
    key = next(k for k in rows[0] if "fractional" in k)
    return statistics.fmean(float(r[key]) for r in rows[-LAST:])


def main() -> None:
    ap = argparse.ArgumentParser()
    ap.add_argument("--steps", type=int, default=10_000)
    ap.add_argument("--seeds", default="0,1,2")
    ap.add_argument("--out", type=Path, default=Path("runs/learner"))
    args = ap.parse_args()
    seeds = [int(s) for s in args.seeds.split(",")]
    args.out.mkdir(parents=True, exist_ok=True)
    jobs = [(s, seed) for seed in seeds for s in SETTINGS]
    with cf.ThreadPoolExecutor(2) as pool:
        runs = list(pool.map(lambda j: _run(args.out, j[0], j[1], args.steps), jobs))
    summary = {}
    for setting in SETTINGS:
        mine = [r for r in runs if r["setting"] == setting]
        finals = [_last_success(args.out / f"{setting}-s{r['seed']}") for r in mine]
        summary[setting] = {
            "steps_per_s": statistics.fmean(args.steps / r["seconds"] for r in mine),
            "last_success": finals,
            "mean": statistics.fmean(finals),
            "spread": max(finals) - min(finals),
        }
    (args.out / "summary.json").write_text(json.dumps(summary, indent=2))
    print(json.dumps(summary, indent=2))


if __name__ == "__main__":
    main()
