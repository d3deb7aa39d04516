"""Files written whole or not at all: the content goes to a temporary name beside the target,
then replaces it in one rename (a reader never sees half a file; a crash leaves the old one)."""

from __future__ import annotations

import os
from pathlib import Path

#: The suffix of a file being written.
TMP_SUFFIX = ".tmp"


def write_bytes(path: Path, data: bytes) -> None:
    path = Path(path)
    tmp = path.with_name(path.name + TMP_SUFFIX)
    tmp.write_bytes(data)
    os.replace(tmp, path)


def write_text(path: Path, text: str) -> None:
    write_bytes(path, text.encode())
