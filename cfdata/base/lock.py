"""Exclusive locks on outputs: a second writer to the same recording, model folder or run
folder is refused with one line instead of mixing its files with the first one's.

The lock is ``fcntl.flock`` on a lock file beside the output (``NAME.mcap.lock``, or
``FOLDER.lock`` for a model or run folder): the kernel releases it when the process ends,
however it ends, so a killed writer never leaves a stale lock. The holder removes the lock file
before it lets go, so a finished or refused command leaves nothing beside its output (a killed
one leaves an unlocked file, which the next writer takes). A writer that locked a file another
removed meanwhile sees that its inode is no longer the path's, and locks the path afresh.

Example:
    >>> import pathlib, tempfile
    >>> tmp = pathlib.Path(tempfile.mkdtemp())
    >>> from cfdata.base.lock import output_lock
    >>> out = tmp / "x.mcap"
    >>> with output_lock(out):
    ...     _ = out.write_bytes(b"data")  # the only writer of x.mcap* meanwhile
    ...
    >>> sorted(p.name for p in tmp.iterdir())  # its holder removed the lock file
    ['x.mcap']
"""

from __future__ import annotations

import contextlib
import fcntl
import os
from collections.abc import Iterator
from pathlib import Path

from cfdata.base.errors import OutputError
from cfdata.base.outputs import make_folder


def lock_path(output: Path) -> Path:
    output = Path(output)
    return output.with_name(output.name + ".lock")


def _open_locked(path: Path, output: Path, wait: bool = False) -> int:
    """An fd holding the exclusive lock of ``path``, the file now at that path (``wait``: until
    the holder lets go, else refused at once)."""
    while True:
        try:
            make_folder(path.parent)  # removed again if a refusal leaves it empty
            fd = os.open(path, os.O_RDWR | os.O_CREAT, 0o644)
        except OSError as exc:
            raise OutputError(f"cannot write {path.parent}: {exc.strerror}") from None
        try:
            fcntl.flock(fd, fcntl.LOCK_EX | (0 if wait else fcntl.LOCK_NB))
        except BlockingIOError:
            holder = os.pread(fd, 32, 0).decode(errors="replace").strip() or "?"
            os.close(fd)
            raise OutputError(
                f"{output} is being written by another process (pid {holder}); wait for it or "
                "choose another output"
            ) from None
        try:
            if os.stat(path).st_ino == os.fstat(fd).st_ino:
                return fd
        except FileNotFoundError:
            pass
        os.close(fd)  # the holder before us removed it: lock the file now at the path


@contextlib.contextmanager
def output_lock(output: Path, wait: bool = False) -> Iterator[Path]:
    """Hold the exclusive lock of ``output`` (a file or a folder) for the block; the lock file
    is gone after it. Another holder: refused in one line, or waited for with ``wait``."""
    path = lock_path(output)
    fd = _open_locked(path, output, wait)
    try:
        os.ftruncate(fd, 0)
        os.pwrite(fd, str(os.getpid()).encode(), 0)
        yield path
    finally:
        with contextlib.suppress(FileNotFoundError):
            path.unlink()  # while still locked: a writer waiting on it locks afresh
        os.close(fd)  # releases the lock
