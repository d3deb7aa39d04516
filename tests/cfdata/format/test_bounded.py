"""Nothing is allocated that the file does not hold: every length a recording claims is checked
against its bytes before it is read, by the reader, validate, export and recover."""

from __future__ import annotations

import io
import json
import subprocess
import sys
from pathlib import Path

import pytest
import zstandard
from mcap.records import Chunk

from cfdata.base.errors import CorruptRecordingError
from cfdata.format import bounded, codec, schema
from cfdata.format.reader import open_recording
from cfdata.recording.validate import validate
from tests import crafted

#: a command's peak memory may exceed the intact file's run by twice the file plus this
ALLOWANCE = 48 << 20


@pytest.fixture(scope="module")
def claims(cf_file, tmp_path_factory) -> dict[str, Path]:
    tmp = tmp_path_factory.mktemp("claims")
    out = {}
    for k, (name, data) in enumerate(crafted.claims(cf_file).items()):
        out[name] = tmp / f"claim-{k}.mcap"
        out[name].write_bytes(data)
    return out


def test_every_place_is_crafted(claims):
    assert len(claims) == 11
    assert all("2**" in name for name in claims)


def test_open_recording_refuses_a_claim_or_reads_what_is_there(claims, cf_file):
    """No claim reaches an allocation: reading either refuses the file in one line or gives
    the episodes it holds; validate finds every claim."""
    intact = len(list(open_recording(cf_file).episodes()))
    refused = 0
    for name, path in claims.items():
        try:
            rec = open_recording(path)
            episodes = list(rec.episodes())
        except CorruptRecordingError as exc:
            refused += 1
            assert "\n" not in str(exc), name
            continue
        assert 0 < len(episodes) <= intact, name
        assert not validate(rec).ok, f"{name}: validate did not find the claim"
    assert refused >= 3  # the attachment claims and the metadata map at least


def test_a_torn_file_is_read_up_to_the_claim(claims, cf_file):
    rec = open_recording(claims["torn, claims 2**40: attachment record length"])
    assert rec.torn and not rec.complete
    assert 0 < len(list(rec.episodes())) < len(list(open_recording(cf_file).episodes()))


def _peak_kib(*args: str) -> tuple[int, int, str]:
    """(exit code, peak resident memory in KiB, stderr) of ``python -m ARGS`` run as the only
    child of a fresh process."""
    probe = (
        "import resource, subprocess, sys; "
        "r = subprocess.run([sys.executable, '-m', *sys.argv[1:]], capture_output=True); "
        "sys.stderr.buffer.write(r.stderr); "
        "print(r.returncode, resource.getrusage(resource.RUSAGE_CHILDREN).ru_maxrss)"
    )
    out = subprocess.run(
        [sys.executable, "-c", probe, *args], capture_output=True, text=True, check=True
    )
    code, peak = out.stdout.split()
    return int(code), int(peak), out.stderr


@pytest.mark.slow
@pytest.mark.parametrize("command", ["info", "validate", "export", "recover"])
def test_peak_memory_stays_within_twice_the_file(claims, cf_file, tmp_path, command):
    def args(path: Path, k: int) -> list[str]:
        tail = {"export": ["--out", str(tmp_path / f"e{k}")]}.get(command, [])
        if command == "recover":
            tail = ["--out", str(tmp_path / f"r{k}.mcap")]
        return ["cfdata", command, str(path), *tail]

    code, base, _ = _peak_kib(*args(cf_file, -1))
    assert code == 0, f"{command} on the intact file exited {code}"
    limit = base + (2 * cf_file.stat().st_size + ALLOWANCE) // 1024
    for k, (name, path) in enumerate(claims.items()):
        code, peak, err = _peak_kib(*args(path, k))
        where = f"{name}: {command} exited {code}\n{err[-500:]}"
        assert code == 2 or (code in (0, 1) and command == "validate") or code == 0, where
        assert "Traceback" not in err and "MemoryError" not in err, where
        if code == 2:
            assert len(err.strip().splitlines()) == 1, where
        assert peak <= limit, f"{name}: {command} peaked at {peak} KiB (intact {base} KiB)"


def _chunk(data: bytes, size: int, compression: str = "zstd") -> Chunk:
    return Chunk(
        compression=compression,
        data=data,
        message_end_time=0,
        message_start_time=0,
        uncompressed_crc=0,
        uncompressed_size=size,
    )


def test_a_chunk_is_decompressed_no_further_than_it_claims():
    plain = b"abc" * 1000
    frame = zstandard.ZstdCompressor().compress(plain)
    no_size = zstandard.ZstdCompressor(write_content_size=False).compress(plain)
    assert bounded.chunk_data(_chunk(frame, len(plain))) == plain
    assert bounded.chunk_data(_chunk(no_size, len(plain))) == plain
    for size in (len(plain) - 1, len(plain) + 1):
        with pytest.raises(CorruptRecordingError, match="holds"):
            bounded.chunk_data(_chunk(no_size, size))
    with pytest.raises(CorruptRecordingError, match="at most"):
        bounded.chunk_data(_chunk(no_size, crafted.HUGE))
    with pytest.raises(CorruptRecordingError, match="does not decompress"):
        bounded.chunk_data(_chunk(b"not zstd at all", 10))
    with pytest.raises(CorruptRecordingError, match="compression"):
        bounded.chunk_data(_chunk(plain, len(plain), "lz5"))


def test_the_bounded_reader_reads_up_to_the_end_and_refuses_past_it():
    r = bounded.BoundedReader(io.BytesIO(b"0123456789"), "x")
    assert r.read(10) == b"0123456789"
    assert r.read(0) == b""
    r.seek(8)
    assert r.read() == b"89"
    r.seek(8)
    with pytest.raises(CorruptRecordingError, match="claims 3 bytes; the file holds 2 more"):
        r.read(3)
    assert r.tell() == 8  # nothing was read


def test_an_episode_block_whose_counts_exceed_its_values_is_refused(cf_file):
    ep = next(open_recording(cf_file).episodes())
    block = schema.EpisodeBlockMsg.FromString(codec.episode_to_block(ep, []))
    assert codec.episode_from_block(block.SerializeToString())[0].observations.shape[0] == len(
        ep.observations
    )
    for field, value in (("steps", 2**32 - 1), ("steps", len(ep) + 1)):
        bad = schema.EpisodeBlockMsg.FromString(block.SerializeToString())
        setattr(bad.info, field, value)
        with pytest.raises(ValueError, match="counts give"):
            codec.episode_from_block(bad.SerializeToString())
    bad = schema.EpisodeBlockMsg.FromString(block.SerializeToString())
    bad.observation_dim = 10**9
    with pytest.raises(ValueError, match="observations"):
        codec.episode_from_block(bad.SerializeToString())
    bad = schema.EpisodeBlockMsg.FromString(block.SerializeToString())
    del bad.times[-1]
    with pytest.raises(ValueError, match="times"):
        codec.episode_from_block(bad.SerializeToString())
    assert json.loads(block.info.task_params_json or "{}") == ep.task_params
