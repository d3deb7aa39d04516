"""Start-up time of the command-line tools beside ``python -c pass``.

Target: ``cfdata --help`` and ``cfdata info FILE`` under 0.3 s. Each command runs ``--repeats``
times in a fresh process; the median wall time is reported. The project is byte-compiled first,
as an installed package would be.

    python benchmarks/bench_startup.py
"""

from __future__ import annotations

import argparse
import json
import statistics
import subprocess
import sys
import tempfile
import time
from pathlib import Path

BIN = Path(sys.executable).parent


def median_time(cmd: list[str], repeats: int) -> float:
    times = []
    for _ in range(repeats):
        t = time.perf_counter()
        subprocess.run(cmd, check=True, stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL)
        times.append(time.perf_counter() - t)
    return statistics.median(times)


def main() -> None:
    ap = argparse.ArgumentParser()
    ap.add_argument("--repeats", type=int, default=15)
    args = ap.parse_args()
    # byte-compile the project as an install would (PYTHONDONTWRITEBYTECODE may be set)
    root = Path(__file__).resolve().parents[1]
    packages = [str(root / p) for p in ("cfdata", "cfmodels", "cftrain")]
    subprocess.run([sys.executable, "-m", "compileall", "-q", *packages], check=True)
    tmp = Path(tempfile.mkdtemp(prefix="cfdata-bench-"))
    rec = tmp / "r.mcap"
    subprocess.run(
        [BIN / "cfdata", "record", "--count", "3", "--horizon", "6", "--out", rec],
        check=True,
        stdout=subprocess.DEVNULL,
    )
    commands = {
        "python -c pass": [sys.executable, "-c", "pass"],
        "cfdata --help": [BIN / "cfdata", "--help"],
        "cfdata info FILE": [BIN / "cfdata", "info", rec],
        "cfdata info --json FILE": [BIN / "cfdata", "info", "--json", rec],
        "cfmodels --help": [BIN / "cfmodels", "--help"],
        "cftrain --help": [BIN / "cftrain", "--help"],
    }
    out = {name: median_time([str(c) for c in cmd], args.repeats) for name, cmd in commands.items()}
    base = out["python -c pass"]
    for name, seconds in out.items():
        print(f"{name:26s} {seconds:6.3f} s  ({seconds / base:4.1f}x python -c pass)")
    print(json.dumps({k: round(v, 4) for k, v in out.items()}))


if __name__ == "__main__":
    main()
