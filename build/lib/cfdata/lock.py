"""Exclusive locks on outputs: a second writer to the same recording, model folder or run
folder is refused with one line instead of mixing its files with the first one's.

The lock is ``fcntl.flock`` on a lock file beside the output (``NAME.mcap.lock``, or
``FOLDER.lock`` for a model or run folder): the kernel releases it when the process ends,
however it ends, so a killed writer never leaves a stale lock. The lock file itself stays
(removing it would race with a writer about to lock it).

Example:
    with output_lock(Path("recordings/x.mcap")):
        ...  # the only writer of recordings/x.mcap*
"""

from __future__ import annotations

import contextlib
import fcntl
import os
from collections.abc import Iterator
from pathlib import Path

from cfdata.errors import ConfigError


def lock_path(output: Path) -> Path:
    output = Path(output)
    return output.with_name(output.name + ".lock")


@contextlib.contextmanager
def output_lock(output: Path) -> Iterator[Path]:
    """Hold the exclusive lock of ``output`` (a file or a folder) for the block."""
    path = lock_path(output)
    try:
        path.parent.mkdir(parents=True, exist_ok=True)
        fd = os.open(path, os.O_RDWR | os.O_CREAT, 0o644)
    except OSError as exc:
        raise ConfigError(f"cannot write {path.parent}: {exc.strerror}") from None
    try:
        try:
            fcntl.flock(fd, fcntl.LOCK_EX | fcntl.LOCK_NB)
        except BlockingIOError:
            holder = os.pread(fd, 32, 0).decode(errors="replace").strip() or "?"
            raise ConfigError(
                f"{output} is being written by another process (pid {holder}); wait for it or "
                "choose another output"
            ) from None
        os.ftruncate(fd, 0)
        os.pwrite(fd, str(os.getpid()).encode(), 0)
        yield path
    finally:
        os.close(fd)  # releases the lock
