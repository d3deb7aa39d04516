"""Output silenced at the file-descriptor level, for what native code (pybullet's build line,
Ray's C++ logging) writes around Python's own streams, and a library's Python warnings about a
file the toolkit refuses or reads anyway."""

from __future__ import annotations

import contextlib
import os
import re
import sys
import warnings
from collections.abc import Iterator


@contextlib.contextmanager
def quiet_fds(*fds: int) -> Iterator[None]:
    """File descriptors ``fds`` (default: 1 and 2) to /dev/null for the block, then back."""
    fds = fds or (1, 2)
    sys.stdout.flush()
    sys.stderr.flush()
    saved = [os.dup(fd) for fd in fds]
    devnull = os.open(os.devnull, os.O_WRONLY)
    try:
        for fd in fds:
            os.dup2(devnull, fd)
        yield
    finally:
        for fd, old in zip(fds, saved, strict=True):
            os.dup2(old, fd)
        for fd in (*saved, devnull):
            os.close(fd)


@contextlib.contextmanager
def no_warnings_from(*packages: str) -> Iterator[None]:
    """Python warnings raised in ``packages`` (and their modules) ignored for the block, e.g.
    torch's note on the pickle protocol of a file that is then refused in one line."""
    with warnings.catch_warnings():
        for package in packages:
            warnings.filterwarnings("ignore", module=rf"{re.escape(package)}(\.|$)")
        yield
