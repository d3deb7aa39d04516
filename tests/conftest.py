"""Shared fixtures: tiny real recordings made once per test session."""

from __future__ import annotations

from pathlib import Path

import pytest

from cfdata.config import Mode, RecordConfig
from cfdata.record import record

#: Small but real: a few triplets with short horizons on the real CausalWorld.
TINY = dict(count=3, horizon=8, seed=7)


def make(tmp: Path, name: str, **kw) -> Path:
    cfg = RecordConfig(out=tmp / f"{name}.mcap", **{**TINY, **kw})
    return record(cfg)[0]


@pytest.fixture(scope="session")
def rec_dir(tmp_path_factory) -> Path:
    return tmp_path_factory.mktemp("recordings")


@pytest.fixture(scope="session")
def cf_file(rec_dir) -> Path:
    return make(rec_dir, "cf")


@pytest.fixture(scope="session")
def paper_file(rec_dir) -> Path:
    return make(rec_dir, "paper", mode=Mode.PAPER, paper_epoch=2)


@pytest.fixture(scope="session")
def plain_file(rec_dir) -> Path:
    return make(
        rec_dir, "plain", mode=Mode.PLAIN, count=2, episode_steps=25, confounders=(), intervene=None
    )


@pytest.fixture(autouse=True)
def _triplet_cache(tmp_path_factory, monkeypatch):
    """Point cfmodels' triplet cache at a per-session temporary folder."""
    monkeypatch.setenv("CFMODELS_CACHE", str(tmp_path_factory.getbasetemp() / "triplet-cache"))
