"""Counting a benchmark's sides in executed instructions under valgrind's callgrind (shared by
``count_plain.py`` and ``count_triplets.py``).

A counting script runs itself once per side and repeat count, under callgrind, as a worker:
``SCRIPT --work SIDE --times K --folder F --source S ...``. Each side is counted in a process
doing its workload once and in one doing it twice; the difference is one warm workload, with
the imports and set-up cancelled.
"""

from __future__ import annotations

import argparse
import os
import re
import shutil
import subprocess
import sys
from concurrent.futures import ThreadPoolExecutor
from pathlib import Path


def add_worker_options(ap: argparse.ArgumentParser, sides: tuple[str, ...]) -> None:
    """``--jobs`` and the hidden options of a worker process."""
    ap.add_argument("--jobs", type=int, default=2, help="callgrind processes at a time")
    ap.add_argument("--work", choices=sides, help=argparse.SUPPRESS)
    ap.add_argument("--times", type=int, default=1, help=argparse.SUPPRESS)
    ap.add_argument("--folder", type=Path, help=argparse.SUPPRESS)
    ap.add_argument("--source", type=Path, help=argparse.SUPPRESS)


def is_worker(ap: argparse.ArgumentParser, args: argparse.Namespace) -> bool:
    """Whether this process is a counted worker; as the driver, valgrind must be there (exit 2
    with one line if not)."""
    if args.work:
        if args.folder is None or args.source is None:
            ap.error("--work needs --folder and --source")
        return True
    if shutil.which("valgrind") is None:
        print(f"{ap.prog} needs valgrind (Debian: apt-get install valgrind)", file=sys.stderr)
        raise SystemExit(2)
    return False


def count(side: str, times: int, tmp: Path, args: list[str], script: str) -> int:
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


def warm_counts(
    sides: tuple[str, ...], tmp: Path, args: list[str], script: str, jobs: int
) -> dict[str, int]:
    """Each side's instructions for one warm workload (twice minus once), ``jobs`` at a time."""
    runs = [(side, times) for side in sides for times in (2, 1)]  # the longest first
    with ThreadPoolExecutor(jobs) as pool:
        found = dict(zip(runs, pool.map(lambda r: count(*r, tmp, args, script), runs), strict=True))
    return {side: found[side, 2] - found[side, 1] for side in sides}
