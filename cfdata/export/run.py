"""``cfdata export``: the chosen format's export (:mod:`cfdata.export.formats`), and one line
saying what it wrote."""

from __future__ import annotations

import importlib
from pathlib import Path

from cfdata.base.errors import ConfigError
from cfdata.export import formats


def run_export(files: list[Path], cfg) -> str:
    """``cfdata export`` (an :class:`cfdata.export.config.ExportConfig`): writes the export and
    returns one line saying what was written. The format's packages are imported before any
    work, so that a missing one is one line."""
    if not files:
        raise ConfigError("give at least one recording")
    fmt = formats.load(cfg.format)
    for package in fmt.NEEDS:
        importlib.import_module(package)
    return fmt.write(files, cfg)
