"""Files written whole or not at all: the content goes to a temporary name beside the target,
then replaces it in one rename (a reader never sees half a file; a process that dies midway
leaves the old one; nothing is fsynced, so a power cut may not).

Example:
    >>> import tempfile
    >>> out = Path(tempfile.mkdtemp()) / "u.npy"
    >>> with replacing(out, PARTIAL_SUFFIX) as tmp:
    ...     _ = tmp.write_bytes(b"whole")
    ...     out.exists(), tmp.name
    (False, 'u.npy.partial')
    >>> out.read_bytes(), tmp.exists()
    (b'whole', False)
"""

from __future__ import annotations

import contextlib
import os
from collections.abc import Iterator
from pathlib import Path

#: The suffix of a file or folder still being written (a recording's, an export's, ...).
PARTIAL_SUFFIX = ".partial"
#: The suffix of a small file (JSON, a pointer) being replaced.
TMP_SUFFIX = ".tmp"


def partial_path(path: Path, suffix: str = PARTIAL_SUFFIX) -> Path:
    """``path`` with ``suffix`` added to its name: where it is written until finished."""
    path = Path(path)
    return path.with_name(path.name + suffix)


@contextlib.contextmanager
def replacing(path: Path, suffix: str = TMP_SUFFIX) -> Iterator[Path]:
    """Yield the temporary path to write ``path``'s content to; when the block ends, it
    replaces ``path`` in one rename. On an error the temporary file is removed and ``path``
    is left as it was."""
    tmp = partial_path(path, suffix)
    try:
        yield tmp
        os.replace(tmp, path)
    finally:
        tmp.unlink(missing_ok=True)


def write_bytes(path: Path, data: bytes) -> None:
    """Write ``data`` to ``path`` whole or not at all."""
    with replacing(Path(path)) as tmp:
        tmp.write_bytes(data)


def write_text(path: Path, text: str) -> None:
    """Write ``text`` (UTF-8) to ``path`` whole or not at all."""
    write_bytes(path, text.encode())
