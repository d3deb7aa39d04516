"""A small real comparison of the training variants (run by hand; long).

    python benchmarks/compare_variants.py --cf-model runs/cf/default --steps 50000 --seeds 0 1

Trains intervene, cf-intervene and causalcf-iter (a small iteration interval) for ``--steps``
each and ``--seeds``, two runs at a time (one per core, torch on one thread each), evaluates
every final checkpoint on P0-P11 with ``--episodes`` per protocol, and writes the report into
``--out``/report. The commands it runs are printed, so any single run can be redone by hand.
"""

from __future__ import annotations

import argparse
import shlex
import subprocess
import sys
from concurrent.futures import ThreadPoolExecutor
from pathlib import Path

CLI = [sys.executable, "-m", "cftrain"]


def run(cmd: list[str]) -> None:
    print("$", shlex.join(cmd[2:]), flush=True)
    subprocess.run(cmd, check=True, stdout=subprocess.DEVNULL)


def job(variant: str, seed: int, args) -> Path:
    out = args.out / f"{variant}-s{seed}"
    cmd = [*CLI, "sac", "--variant", variant, "--steps", str(args.steps), "--seed", str(seed)]
    cmd += ["--out", str(out), "--checkpoint-every", str(args.checkpoint_every)]
    if variant != "intervene":
        cmd += ["--cf-model", str(args.cf_model)]
    if variant == "causalcf-iter":
        cmd += ["--iter-start", str(args.iter_start), "--iter-every", str(args.iter_every)]
    if (out / "checkpoints/latest.json").exists():
        cmd.append("--resume")
    run(cmd)
    run([*CLI, "eval", str(out), "--episodes", str(args.episodes), "--seed", "0"])
    return out


def main() -> None:
    ap = argparse.ArgumentParser()
    ap.add_argument("--cf-model", type=Path, required=True)
    ap.add_argument("--steps", type=int, default=50_000)
    ap.add_argument("--seeds", type=int, nargs="+", default=[0, 1])
    ap.add_argument("--iter-start", type=int, default=20_000)
    ap.add_argument("--iter-every", type=int, default=10_000)
    ap.add_argument("--checkpoint-every", type=int, default=10_000)
    ap.add_argument("--episodes", type=int, default=10)
    ap.add_argument("--parallel", type=int, default=2)
    ap.add_argument("--out", type=Path, default=Path("runs/compare"))
    args = ap.parse_args()
    jobs = [(v, s) for s in args.seeds for v in ("intervene", "cf-intervene", "causalcf-iter")]
    with ThreadPoolExecutor(args.parallel) as pool:
        outs = list(pool.map(lambda vs: job(*vs, args), jobs))
    run([*CLI, "report", *map(str, outs), "--out", str(args.out / "report")])
    print((args.out / "report" / "report.md").read_text())


if __name__ == "__main__":
    main()
