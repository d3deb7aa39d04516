"""What the owned fast write paths (``McapWriter``, the stencils) buy on whole recordings:
``cfdata record`` counterfactual (the main job, the README's command, one worker) and plain,
each timed with the fast paths and with the libraries alone (``CFDATA_FAST_WRITER=0``) in
``--rounds`` rounds, each round both sides in turn (ABBA order over rounds, so that a drift of
the shared machine hits both alike).

    python benchmarks/bench_fast_writer.py [--count 50] [--episodes 2] [--rounds 15]

Prints each side's best CPU seconds (the process's own, which other work on a shared machine
disturbs less than the wall clock), the ratio library / fast of the bests and the median of the
rounds' ratios (above 1: the fast paths are faster).
"""

from __future__ import annotations

import argparse
import os
import statistics
import sys
import tempfile
import time
from dataclasses import replace
from pathlib import Path

sys.path.insert(0, str(Path(__file__).parent))
from common import plain_config  # noqa: E402

from cfdata.format.stencil import FAST_WRITER_ENV  # noqa: E402
from cfdata.recording.config import RecordConfig  # noqa: E402
from cfdata.recording.shard import record_shard  # noqa: E402


def timed(cfg: RecordConfig, fast: bool):
    def run() -> None:
        os.environ[FAST_WRITER_ENV] = "1" if fast else "0"
        record_shard(replace(cfg, out=cfg.out.with_name(f"{int(fast)}.mcap")), 0, lambda n: None)

    return run


def main() -> None:
    ap = argparse.ArgumentParser()
    ap.add_argument("--count", type=int, default=50, help="counterfactual triplets")
    ap.add_argument("--episodes", type=int, default=2, help="plain episodes (834 steps each)")
    ap.add_argument("--rounds", type=int, default=15)
    args = ap.parse_args()
    with tempfile.TemporaryDirectory() as tmp:
        jobs = {
            f"counterfactual, {args.count} triplets": RecordConfig(
                count=args.count, seed=0, out=Path(tmp) / "cf.mcap"
            ),
            f"plain, {args.episodes} episodes": plain_config(args.episodes, Path(tmp) / "p.mcap"),
        }
        for name, cfg in jobs.items():
            fast, library = paired_rounds(timed(cfg, True), timed(cfg, False), args.rounds)
            ratios = [b / a for a, b in zip(fast, library, strict=True)]
            print(
                f"{name}: fast {min(fast):.2f} s, libraries alone {min(library):.2f} s (best of "
                f"{args.rounds}); library / fast {min(library) / min(fast):.3f} (bests), "
                f"{statistics.median(ratios):.3f} (median of rounds)",
                flush=True,
            )


def paired_rounds(a, b, rounds: int) -> tuple[list[float], list[float]]:
    """CPU seconds of ``a()`` and ``b()`` in each of ``rounds`` rounds, a first in even rounds."""
    times: tuple[list[float], list[float]] = ([], [])
    for k in range(rounds):
        for i in (0, 1) if k % 2 == 0 else (1, 0):
            t = time.process_time()
            (a, b)[i]()
            times[i].append(time.process_time() - t)
    return times


if __name__ == "__main__":
    main()
