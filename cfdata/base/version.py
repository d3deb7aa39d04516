"""The installed version of the toolkit, for ``--version`` and the provenance exports record."""

from __future__ import annotations

from importlib.metadata import PackageNotFoundError
from importlib.metadata import version as installed


def version() -> str:
    """The installed version of the toolkit (``"unknown (not installed)"`` from a bare tree)."""
    try:
        return installed("causalcf")
    except PackageNotFoundError:
        return "unknown (not installed)"
