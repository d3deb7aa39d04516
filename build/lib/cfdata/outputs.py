"""Output paths checked before any work starts, so that no recording, fit or evaluation is
thrown away at its end because its output cannot be written.

Example:
    check_file(Path("viz.rrd"), force=False, suffix=".rrd")  # ConfigError with one line if not
    check_folder(Path("runs/eval/step-000050000"))
"""

from __future__ import annotations

import os
from pathlib import Path

from cfdata.errors import ConfigError


def _writable(folder: Path, what: Path) -> None:
    try:
        folder.mkdir(parents=True, exist_ok=True)
        probe = folder / f".write-test-{os.getpid()}"
        probe.touch()
        probe.unlink()
    except OSError as exc:
        raise ConfigError(f"cannot write {what}: {exc.strerror}") from None


def check_folder(folder: Path) -> None:
    """``folder`` is, or can be made, a writable folder."""
    folder = Path(folder)
    if folder.exists() and not folder.is_dir():
        raise ConfigError(f"{folder} is a file, not a folder")
    _writable(folder, folder)


def check_file(path: Path, force: bool = False, suffix: str | None = None) -> None:
    """``path`` can be written as a file: the suffix asked for, not a folder, not an existing
    file unless ``force``, and its folder writable."""
    path = Path(path)
    if suffix is not None and path.suffix != suffix:
        raise ConfigError(f"{path}: the output must be a {suffix} file")
    if path.is_dir():
        raise ConfigError(f"{path} is a folder, not a file")
    if path.exists() and not force:
        raise ConfigError(f"{path} exists; pass --force to overwrite it")
    _writable(path.parent, path)
