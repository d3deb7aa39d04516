"""A recorder killed with SIGKILL loses only the episode in progress."""

import os
import signal
import subprocess
import sys
import time

import pytest
from typer.testing import CliRunner

from cfdata.base.errors import RecordingError
from cfdata.cli import app
from cfdata.format.reader import open_recording
from cfdata.recording.validate import validate


def _generic_episode_messages(path) -> int:
    """EpisodeInfo messages a generic MCAP reader (mcap's own StreamReader, no cfdata code)
    finds in a torn file before its tear."""
    from mcap.records import Channel, Message
    from mcap.stream_reader import StreamReader

    channels, n = {}, 0
    with open(path, "rb") as f:
        try:
            for record in StreamReader(f).records:
                if isinstance(record, Channel):
                    channels[record.id] = record.topic
                elif isinstance(record, Message) and channels.get(record.channel_id) == (
                    "/cfdata/episode"
                ):
                    n += 1
        except Exception:  # the tear
            pass
    return n


def _episodes(path):
    try:
        return len(list(open_recording(path).episodes()))
    except (RecordingError, OSError):
        return 0


@pytest.mark.slow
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
    # every episode the cfdata reader keeps sits in a closed chunk: generic readers see it too
    assert _generic_episode_messages(partial) >= len(episodes)

    runner = CliRunner()
    info = runner.invoke(app, ["info", "--json", str(partial)])
    assert info.exit_code == 0 and '"complete": false' in info.output

    result = runner.invoke(app, ["recover", str(partial)])
    assert result.exit_code == 0, result.output
    fixed = open_recording(out)
    assert fixed.complete and len(list(fixed.episodes())) == len(episodes)
    assert validate(fixed, resimulate=2).ok
