"""What the owned fast write paths (``McapWriter``, the stencils) buy on whole recordings:
``cfdata record`` counterfactual (the main job, the README's command, one worker) and plain,
each timed with the fast paths and with the libraries alone (``CFDATA_FAST_WRITER=0``),
interleaved, the best of ``--repeats`` rounds.

    python benchmarks/bench_fast_writer.py [--count 200] [--episodes 4] [--repeats 3]

Prints each side's seconds and the ratio library / fast (above 1: the fast paths are faster).
"""

from __future__ import annotations

import argparse
import os
import sys
import tempfile
from dataclasses import replace
from pathlib import Path

sys.path.insert(0, str(Path(__file__).parent))
from common import interleaved_best_of, plain_config  # noqa: E402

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
    ap.add_argument("--count", type=int, default=200, help="counterfactual triplets")
    ap.add_argument("--episodes", type=int, default=4, help="plain episodes (834 steps each)")
    ap.add_argument("--repeats", type=int, default=3)
    args = ap.parse_args()
    with tempfile.TemporaryDirectory() as tmp:
        jobs = {
            f"counterfactual, {args.count} triplets": RecordConfig(
                count=args.count, seed=0, out=Path(tmp) / "cf.mcap"
            ),
            f"plain, {args.episodes} episodes": plain_config(args.episodes, Path(tmp) / "p.mcap"),
        }
        for name, cfg in jobs.items():
            fast, library = interleaved_best_of(
                timed(cfg, True), timed(cfg, False), repeats=args.repeats
            )
            print(
                f"{name}: fast {fast:.2f} s, libraries alone {library:.2f} s, "
                f"library / fast {library / fast:.3f}",
                flush=True,
            )


if __name__ == "__main__":
    main()
