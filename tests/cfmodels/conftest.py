"""Recordings with enough triplets to split and fit on, still tiny."""

from __future__ import annotations

from pathlib import Path

import pytest

from cfdata.recording.config import Factual
from tests.helpers import make, once


@pytest.fixture(scope="session")
def canonical_file(rec_dir) -> Path:
    out = rec_dir / "canonical.mcap"
    return once(
        out,
        lambda: make(rec_dir, "canonical", count=4, horizon=6, seed=4, factual=Factual.CANONICAL),
    )


@pytest.fixture(scope="session")
def long_file(rec_dir) -> Path:
    """Another horizon than ``fit_file``."""
    return once(rec_dir / "long.mcap", lambda: make(rec_dir, "long", count=2, horizon=9))
