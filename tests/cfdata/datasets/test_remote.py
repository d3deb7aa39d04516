"""Recordings through pyarrow.fs (here its file:// filesystem: the code path object stores take)."""

import pytest

from cfdata.base.errors import (
    CorruptRecordingError,
    OutputError,
    RecordingNotFoundError,
)
from cfdata.cli import app
from cfdata.datasets.manifest import manifest_path
from cfdata.datasets.sources import open_dataset
from cfdata.recording.config import RecordConfig
from cfdata.recording.recorder import record
from tests.cli import invoke, one_line_error
from tests.helpers import TINY, messages

RUN = {**TINY, "count": 4, "workers": 2, "start_time": 1.8e9}


def test_uploaded_shards_and_manifest_read_back_as_the_local_dataset(tmp_path):
    dest = f"file://{tmp_path}/bucket/push"
    local = record(RecordConfig(out=tmp_path / "stage/push.mcap", upload=dest, **RUN))
    remote = sorted(p.name for p in (tmp_path / "bucket/push").iterdir())
    assert remote == ["push-01of02.mcap", "push-02of02.mcap", "push.manifest.json"]
    fetched = open_dataset(f"{dest}/push.manifest.json")  # through the cache
    for a, b in zip(local, [r.path for r in fetched.recordings], strict=True):
        assert messages(a) == messages(b)
    r = invoke(app, "fetch", f"{dest}/push.manifest.json", "--out", tmp_path / "copy")
    assert r.exit_code == 0, r.output
    got = open_dataset(tmp_path / "copy/push.manifest.json")
    assert [len(x.triplet_links()) for x in got.recordings] == [2, 2]
    # fetched again: kept; a local file that differs is never overwritten
    again = invoke(app, "fetch", f"{dest}/push.manifest.json", "--out", tmp_path / "copy")
    assert again.exit_code == 0, again.output
    (tmp_path / "copy/push-02of02.mcap").write_bytes(b"mine")
    line = one_line_error(
        invoke(app, "fetch", f"{dest}/push.manifest.json", "--out", tmp_path / "copy")
    )
    assert "differs" in line and (tmp_path / "copy/push-02of02.mcap").read_bytes() == b"mine"


def test_an_existing_destination_is_refused_before_anything_runs(tmp_path):
    dest = f"file://{tmp_path}/bucket"
    record(RecordConfig(out=tmp_path / "a/r.mcap", upload=dest, **{**RUN, "workers": 1}))
    kept = (tmp_path / "bucket/r.mcap").read_bytes()
    with pytest.raises(OutputError, match="already exists"):
        record(RecordConfig(out=tmp_path / "b/r.mcap", upload=dest, **{**RUN, "workers": 1}))
    assert (tmp_path / "bucket/r.mcap").read_bytes() == kept
    assert not (tmp_path / "b/r.mcap").exists()


def test_bad_destinations_and_sources_are_one_line(tmp_path):
    (tmp_path / "file").write_text("x")
    bad = [
        ["record", "--upload", "bucket/x", "--out", tmp_path / "x.mcap"],
        ["record", "--upload", f"file://{tmp_path}/file/sub", "--out", tmp_path / "x.mcap"],
        ["record", "--upload", "nope://b/x", "--out", tmp_path / "x.mcap"],
        ["fetch", "recordings/x.manifest.json"],
        ["fetch", f"file://{tmp_path}/missing.manifest.json", "--out", tmp_path / "c"],
    ]
    for args in bad:
        one_line_error(invoke(app, *args))
    assert not (tmp_path / "x.mcap").exists()
    assert manifest_path(tmp_path / "x.mcap").exists() is False


def _flip_one_byte(path):
    data = bytearray(path.read_bytes())
    data[len(data) // 2] ^= 0xFF
    path.write_bytes(bytes(data))


def test_a_same_size_change_at_the_source_is_fetched_anew(tmp_path, monkeypatch):
    import json

    from cfdata.datasets.manifest import sha256_file
    from cfdata.datasets.remote import fetch
    from cfdata.format.reader import open_recording

    monkeypatch.setenv("CFDATA_CACHE", str(tmp_path / "cache"))
    dest = f"file://{tmp_path}/bucket"
    record(RecordConfig(out=tmp_path / "stage/one.mcap", upload=dest, **{**RUN, "workers": 1}))
    remote = tmp_path / "bucket/one.mcap"
    (first,) = open_dataset(f"{dest}/one.mcap").recordings  # a single recording: no manifest hash
    assert first.path.read_bytes() == remote.read_bytes()
    size = remote.stat().st_size
    _flip_one_byte(remote)
    assert remote.stat().st_size == size
    (again,) = open_dataset(f"{dest}/one.mcap").recordings
    assert again.path.read_bytes() == remote.read_bytes()  # not the old bytes

    record(RecordConfig(out=tmp_path / "stage/two.mcap", upload=dest, **RUN))
    manifest = f"{dest}/two.manifest.json"
    open_dataset(manifest)
    shard = tmp_path / "bucket/two-01of02.mcap"
    kept = (tmp_path / "cache").rglob("two-01of02.mcap").__next__().read_bytes()
    _flip_one_byte(shard)  # the shard changed, its manifest did not
    assert (
        open_dataset(manifest).recordings[0].path.read_bytes() == kept
    )  # the copy the manifest names
    with pytest.raises(CorruptRecordingError, match="does not match the SHA-256"):
        fetch(manifest, tmp_path / "elsewhere")  # a fresh copy of a corrupt source: refused
    entry = json.loads((tmp_path / "bucket/two.manifest.json").read_text())
    entry["shards"][0]["sha256"] = sha256_file(shard)  # a new version of the dataset
    (tmp_path / "bucket/two.manifest.json").write_text(json.dumps(entry))
    got = open_dataset(manifest).recordings
    assert got[0].path.read_bytes() == shard.read_bytes()
    assert open_recording(got[1].path).complete


def test_caches_follow_xdg_cache_home_and_fetch_from_the_command_line_refuses_a_differing_file(
    tmp_path,
):
    import os
    import subprocess
    import sys

    env = {**os.environ, "XDG_CACHE_HOME": str(tmp_path / "xdg")}
    env.pop("CFMODELS_CACHE", None)
    env.pop("CFDATA_CACHE", None)
    code = (
        "from cfmodels.cache import default_cache_dir; from cfdata.datasets.remote import _cache; "
        "print(default_cache_dir()); print(_cache('file:///x.mcap').parent)"
    )
    out = subprocess.run([sys.executable, "-c", code], env=env, capture_output=True, text=True)
    assert out.stdout.split() == [
        str(tmp_path / "xdg/causalcf/triplets"),
        str(tmp_path / "xdg/causalcf/remote"),
    ]

    from tests import cli

    dest = f"file://{tmp_path}/bucket"
    record(RecordConfig(out=tmp_path / "stage/one.mcap", upload=dest, **{**RUN, "workers": 1}))
    fetched = cli.run_subprocess("cfdata", "fetch", f"{dest}/one.mcap", "--out", tmp_path / "mine")
    assert fetched.exit_code == 0
    _flip_one_byte(tmp_path / "bucket/one.mcap")  # the source changed, same size
    line = cli.one_line_error(
        cli.run_subprocess("cfdata", "fetch", f"{dest}/one.mcap", "--out", tmp_path / "mine")
    )
    assert "differs" in line  # a user's folder: never overwritten


def test_a_manifest_naming_a_path_outside_its_folder_is_refused_and_a_refused_fetch_makes_nothing(
    tmp_path,
):
    import json

    from cfdata.datasets.manifest import shard_files
    from cfdata.datasets.remote import fetch

    (tmp_path / "bucket").mkdir()
    (tmp_path / "x.mcap").write_bytes(b"outside")
    manifest = tmp_path / "bucket/evil.manifest.json"
    for name in ("../x.mcap", str(tmp_path / "x.mcap")):
        manifest.write_text(json.dumps({"shards": [{"file": name, "first_item": 0}]}))
        with pytest.raises(CorruptRecordingError, match="not a file beside it"):
            fetch(f"file://{manifest}", tmp_path / "deep/dst")
        with pytest.raises(CorruptRecordingError, match="not a file beside it"):
            shard_files(manifest)
    assert not list((tmp_path / "deep").rglob("*"))  # no file and no output folder made
    assert (tmp_path / "x.mcap").read_bytes() == b"outside"
    with pytest.raises(RecordingNotFoundError, match="is not there"):
        fetch(f"file://{tmp_path}/bucket/missing.mcap", tmp_path / "new")
    assert not (tmp_path / "new").exists()
