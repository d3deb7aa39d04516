"""The fast write paths (:class:`cfdata.format.mcap_writer.McapWriter`, the stencils) against the
libraries alone (``CFDATA_FAST_WRITER=0``: mcap's own writer, protobuf's serialisation of each
message): every mode's recording decodes to the same messages, attachments and metadata."""

import subprocess
import sys
from dataclasses import replace
from pathlib import Path

import numpy as np
import pytest

from cfdata.format.reader import open_recording
from cfdata.format.stencil import FAST_WRITER_ENV, MIN_ROWS
from cfdata.recording.config import Mode, RecordConfig
from cfdata.recording.recorder import record

ROOT = Path(__file__).resolve().parents[3]
#: Runs of at least MIN_ROWS messages, so that the stencils do write them.
MODES = {
    "counterfactual": dict(count=2, horizon=MIN_ROWS + 4),
    "paper": dict(count=2, horizon=MIN_ROWS + 4, paper_epoch=2),
    "plain": dict(count=2, episode_steps=MIN_ROWS + 20),
}


@pytest.mark.parametrize("mode", list(MODES))
def test_every_mode_decodes_the_same_through_the_libraries_alone(mode, tmp_path, monkeypatch):
    paths = {}
    for fast in ("1", "0"):  # the same command in two folders: the same config and header
        monkeypatch.setenv(FAST_WRITER_ENV, fast)
        monkeypatch.chdir((tmp_path / fast).mkdir() or tmp_path / fast)
        cfg = RecordConfig(out=Path("x.mcap"), mode=Mode(mode), seed=3, start_time=1.7e9)
        paths[fast] = record(replace(cfg, **MODES[mode]))[0].resolve()
    same = [sys.executable, str(ROOT / "scripts/same_messages.py"), *map(str, paths.values())]
    r = subprocess.run(same, capture_output=True, text=True)
    assert r.returncode == 0, r.stdout + r.stderr
    fast, library = (list(open_recording(paths[k]).episodes()) for k in ("1", "0"))
    assert len(fast) == len(library) > 0 and max(len(e) for e in fast) >= MIN_ROWS
    for a, b in zip(fast, library, strict=True):
        np.testing.assert_array_equal(a.observations, b.observations)
        np.testing.assert_array_equal(a.actions, b.actions)
