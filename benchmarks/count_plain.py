"""Recording overhead in executed instructions (run by hand: python benchmarks/count_plain.py).

The same two sides as ``bench_record.py --only plain`` (``record`` of plain episodes against
bare stepping, each building its environment), counted by valgrind's callgrind instead of
timed: on this shared machine the timed ratio moves by 10-20% between rounds, an instruction
count repeats (1.0674 twice for the same workload). A third side, ``writer``, is the recording
writer alone, rewriting the same plain episodes (read once from a recording made beforehand).

Each side runs in its own process under callgrind, once doing its workload once and once doing
it twice; the difference is one warm workload, with the imports and set-up cancelled. Six
processes, two at a time: about 35 min on 2 cores with 6 episodes, 16 min with 2 (valgrind:
Debian's ``valgrind`` package). Instructions are not seconds: the simulator's and the
interpreter's code run at different instructions per cycle, so the ratio is a repeatable
stand-in for the timed one, not the same number. Not part of ``make bench``.
"""

from __future__ import annotations

import argparse
import json
import os
import re
import shutil
import subprocess
import sys
import tempfile
from concurrent.futures import ThreadPoolExecutor
from pathlib import Path

SIDES = ("bare", "record", "writer")


def work(side: str, episodes: int, times: int, folder: Path, source: Path) -> None:
    """Do ``side``'s workload ``times`` times (the process callgrind counts)."""
    import torch
    from common import bare_plain, plain_config
    from threadpoolctl import threadpool_limits

    from cfdata.format.denormalise import Denormaliser
    from cfdata.format.reader import open_recording
    from cfdata.format.writer import RecordingWriter
    from cfdata.recording.recorder import record_shard
    from cfdata.sim.actors import PretrainedActor

    torch.set_num_threads(1)
    threadpool_limits(1, user_api="blas")
    if side == "writer":
        src = open_recording(source)
        eps, denorm = list(src.episodes()), Denormaliser.from_header(src.header)
    actor = PretrainedActor("pushing") if side == "bare" else None
    for k in range(times):
        if side == "bare":
            bare_plain(None, actor, episodes)
        elif side == "record":
            record_shard(plain_config(episodes, folder / "plain.mcap"), 0, lambda n: None)
        else:
            with RecordingWriter(folder / f"copy{k}.mcap", src.header, denorm) as w:
                for ep in eps:
                    w.write_episode(ep)


def count(side: str, times: int, tmp: Path, args: list[str], script: str = __file__) -> int:
    """Instructions callgrind counted in one process running ``script --work side --times
    times --folder F *args``: ``side``'s workload ``times`` times."""
    folder = tmp / f"{side}-{times}"
    folder.mkdir()
    log = folder / "valgrind.log"
    cmd = [
        "valgrind",
        "--tool=callgrind",
        f"--callgrind-out-file={folder / 'callgrind.out'}",
        f"--log-file={log}",
        sys.executable,
        script,
        "--work",
        side,
        "--times",
        str(times),
        "--folder",
        str(folder),
        *args,
    ]
    env = {**os.environ, "PYTHONHASHSEED": "0"}  # the same hashes, so the same work, every run
    done = subprocess.run(cmd, capture_output=True, text=True, check=False, env=env)
    found = re.search(r"Collected : (\d+)", log.read_text() if log.exists() else "")
    if done.returncode or not found:
        tail = (done.stderr.strip().splitlines() or ["no output"])[-1]
        raise SystemExit(f"callgrind run {side} x{times} failed: {tail}")
    return int(found.group(1))


def main() -> None:
    ap = argparse.ArgumentParser()
    ap.add_argument(
        "--episodes", type=int, default=6, help="plain episodes a workload (6, as bench_record)"
    )
    ap.add_argument("--jobs", type=int, default=2, help="callgrind processes at a time")
    ap.add_argument("--work", choices=SIDES, help=argparse.SUPPRESS)
    ap.add_argument("--times", type=int, default=1, help=argparse.SUPPRESS)
    ap.add_argument("--folder", type=Path, help=argparse.SUPPRESS)
    ap.add_argument("--source", type=Path, help=argparse.SUPPRESS)
    args = ap.parse_args()
    if args.work:
        if args.folder is None or args.source is None:
            ap.error("--work needs --folder and --source")
        work(args.work, args.episodes, args.times, args.folder, args.source)
        return
    if shutil.which("valgrind") is None:
        print("count_plain.py needs valgrind (Debian: apt-get install valgrind)", file=sys.stderr)
        raise SystemExit(2)
    from common import PLAIN_STEPS, plain_config

    from cfdata.recording.recorder import record_shard

    with tempfile.TemporaryDirectory(prefix="cfdata-count-") as tmp:
        source = record_shard(
            plain_config(args.episodes, Path(tmp) / "source.mcap"), 0, lambda n: None
        )
        runs = [(side, times) for side in SIDES for times in (2, 1)]  # the longest first
        with ThreadPoolExecutor(args.jobs) as pool:
            extra = ["--episodes", str(args.episodes), "--source", str(source)]
            found = pool.map(lambda r: count(r[0], r[1], Path(tmp), extra), runs)
            counts = dict(zip(runs, found, strict=True))
    steps = args.episodes * PLAIN_STEPS
    per_step = {side: (counts[side, 2] - counts[side, 1]) / steps for side in SIDES}
    out = {
        **{f"{side}_instructions_per_step": n for side, n in per_step.items()},
        "record_overhead_instructions": per_step["record"] / per_step["bare"],
        "writer_share_of_bare": per_step["writer"] / per_step["bare"],
    }
    print(json.dumps({k: round(v, 4) for k, v in out.items()}, indent=2))


if __name__ == "__main__":
    main()
