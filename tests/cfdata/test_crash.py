"""A recorder killed with SIGKILL loses only the episode in progress."""

import os
import signal
import subprocess
import sys
import time

from typer.testing import CliRunner

from cfdata.cli import app
from cfdata.errors import RecordingError
from cfdata.reader import open_recording
from cfdata.validate import validate


def _episodes(path):
    try:
        return len(list(open_recording(path).episodes()))
    except (RecordingError, OSError):
        return 0


def test_kill_9_leaves_a_readable_partial_file_that_recovers(tmp_path):
    out = tmp_path / "crash.mcap"
    partial = tmp_path / "crash.mcap.partial"
    cmd = [
        sys.executable,
        "-m",
        "cfdata",
        "record",
        "--count",
        "500",
        "--horizon",
        "10",
        "--out",
        str(out),
    ]
    proc = subprocess.Popen(cmd, stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL)
    try:
        deadline = time.time() + 60
        while time.time() < deadline and _episodes(partial) < 4:
            time.sleep(0.2)
    finally:
        os.kill(proc.pid, signal.SIGKILL)
        proc.wait()
    assert not out.exists() and partial.exists()
    rec = open_recording(partial)
    episodes = list(rec.episodes())
    assert not rec.complete and len(episodes) >= 4
    assert len(list(rec.triplets())) >= 2

    runner = CliRunner()
    info = runner.invoke(app, ["info", "--json", str(partial)])
    assert info.exit_code == 0 and '"complete": false' in info.output

    result = runner.invoke(app, ["recover", str(partial)])
    assert result.exit_code == 0, result.output
    fixed = open_recording(out)
    assert fixed.complete and len(list(fixed.episodes())) == len(episodes)
    assert validate(fixed, resimulate=2).ok
