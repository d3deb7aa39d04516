"""Recording on Ray: an in-process cluster of two nodes (one CPU each, 127.0.0.1 only, token
authentication on) records exactly what the local processes record, and a node lost
mid-recording loses nothing and duplicates nothing."""

import threading
import time

import pytest

from cfdata.base.errors import ConfigError, OutputError
from cfdata.datasets.manifest import manifest_path
from cfdata.datasets.sources import open_dataset
from cfdata.recording.config import RecordConfig
from cfdata.recording.recorder import record
from tests.helpers import TINY, messages

pytestmark = pytest.mark.slow
RUN = {**TINY, "count": 4, "workers": 2, "start_time": 1.8e9}


def test_a_ray_recording_equals_the_local_one_message_for_message(cluster, tmp_path):
    c, _ = cluster
    local = record(RecordConfig(out=tmp_path / "local.mcap", **RUN))
    bucket = f"file://{tmp_path}/bucket"  # each worker uploads its own shard through pyarrow.fs
    remote = record(RecordConfig(out=tmp_path / "ray.mcap", ray=c.address, upload=bucket, **RUN))
    assert [p.name for p in remote] == ["ray-01of02.mcap", "ray-02of02.mcap"]
    for a, b in zip(local, remote, strict=True):
        assert messages(a) == messages(b)  # every message and episode block
        assert (tmp_path / "bucket" / b.name).read_bytes() == b.read_bytes()
    assert (tmp_path / "bucket/ray.manifest.json").is_file()
    shards = open_dataset(manifest_path(tmp_path / "ray.mcap")).recordings
    assert sum(len(list(r.triplets())) for r in shards) == RUN["count"]


def test_a_node_lost_mid_recording_loses_and_duplicates_nothing(cluster, tmp_path):
    c, worker = cluster
    out = tmp_path / "lost.mcap"
    result: dict = {}

    def run() -> None:
        try:
            result["paths"] = record(RecordConfig(out=out, ray=c.address, **RUN))
        except Exception as exc:  # noqa: BLE001 - reported by the assertion below
            result["error"] = exc

    job = threading.Thread(target=run)
    job.start()
    deadline = time.monotonic() + 120
    while not list(tmp_path.glob("*.partial")) and time.monotonic() < deadline:
        time.sleep(0.05)
    c.remove_node(worker)  # its shard is retried on the head node
    job.join(timeout=600)
    assert "paths" in result, f"the recording did not finish: {result.get('error')!r}"
    triplets = [t.index for t in open_dataset(manifest_path(out)).triplets()]
    assert sorted(triplets) == list(range(RUN["count"]))  # complete, each item once
    assert not list(tmp_path.glob("*.partial"))


def test_an_unreachable_cluster_is_one_line(tmp_path):
    with pytest.raises(ConfigError, match="cannot join the Ray cluster"):
        record(RecordConfig(out=tmp_path / "x.mcap", ray="127.0.0.1:1", **RUN))
    assert not list(tmp_path.glob("*.mcap"))


def test_a_destination_a_worker_cannot_write_is_one_line_naming_its_node(tmp_path):
    from cfdata.recording.ray_backend import write_shard

    blocker = tmp_path / "file"
    blocker.write_text("not a folder")
    cfg = RecordConfig(out=blocker / "x.mcap", **RUN)
    with pytest.raises(OutputError, match="on node .*: cannot write .*x-01of02.mcap"):
        write_shard(cfg, 0, lambda n: None)
    assert blocker.read_text() == "not a folder"


def test_a_manifest_naming_a_missing_shard_is_one_line_and_the_rest_stays(tmp_path):
    from cfdata.cli import app
    from tests.cli import invoke, one_line_error

    paths = record(RecordConfig(out=tmp_path / "m.mcap", **{**RUN, "count": 2}))
    kept = paths[0].read_bytes()
    paths[1].unlink()
    for command in ("info", "validate"):
        line = one_line_error(invoke(app, command, manifest_path(tmp_path / "m.mcap")))
        assert "names missing shards: m-02of02.mcap" in line
    assert paths[0].read_bytes() == kept


def test_a_cluster_joined_without_its_token_is_one_line(cluster, tmp_path):
    import os
    import subprocess
    import sys

    c, _ = cluster
    wrong = tmp_path / "token"
    wrong.write_text("0" * 64)
    env = {**os.environ, "RAY_AUTH_TOKEN_PATH": str(wrong)}
    env.pop("RAY_AUTH_TOKEN", None)
    out = tmp_path / "t.mcap"
    cmd = [sys.executable, "-m", "cfdata", "record", "--count", "2", "--horizon", "4"]
    cmd += ["--ray", c.address, "--out", str(out)]
    r = subprocess.run(cmd, capture_output=True, text=True, env=env, timeout=120)
    lines = [ln for ln in (r.stdout + r.stderr).splitlines() if ln.strip()]
    assert r.returncode == 2 and len(lines) == 1, r.stdout + r.stderr
    assert lines[0].startswith("error: cannot join the Ray cluster")
    assert "authentication token" in lines[0]
    assert not list(tmp_path.glob("t*.mcap")) and not list(tmp_path.glob("*.partial"))


def test_progress_reaches_the_driver_batched_and_complete():
    from cfdata.recording.ray_backend import Batched

    sent: list[int] = []
    progress = Batched(sent.append, period=3600)
    for _ in range(7):
        progress(1)
    assert sent == []  # within the period: nothing sent yet
    progress.flush()
    progress.flush()
    assert sent == [7]
    eager = Batched(sent.append, period=0)
    eager(2)
    assert sent == [7, 2]
