"""Files written whole or not at all: the content goes to a temporary name beside the target,
then replaces it in one rename (a reader never sees half a file; a process that dies midway
leaves the old one; nothing is fsynced, so a power cut may not).

Example:
    >>> from pathlib import Path
    >>> from cfdata.base.atomic import PARTIAL_SUFFIX, PARTIAL_TAG, fresh, replacing, swap_folder
    >>> import tempfile
    >>> out = Path(tempfile.mkdtemp()) / "u.npy"
    >>> with replacing(out, PARTIAL_SUFFIX) as tmp:
    ...     _ = tmp.write_bytes(b"whole")
    ...     out.exists(), tmp.name
    (False, 'u.npy.partial')
    >>> out.read_bytes(), tmp.exists()
    (b'whole', False)

A whole folder is written under a fresh name beside its target and swapped in:

    >>> new = fresh(out.with_name("export"), PARTIAL_TAG, folder=True)
    >>> new.name.startswith("export.partial-")
    True
    >>> _ = (new / "steps.parquet").write_bytes(b"new")
    >>> swap_folder(new, out.with_name("export"))
    >>> (out.with_name("export") / "steps.parquet").read_bytes(), new.exists()
    (b'new', False)
"""

from __future__ import annotations

import contextlib
import os
import secrets
import shutil
from collections.abc import Iterator
from pathlib import Path

#: The suffix of a file or folder still being written (a recording's, an export's, ...).
PARTIAL_SUFFIX = ".partial"
#: The suffix of a small file (JSON, a pointer) being replaced.
TMP_SUFFIX = ".tmp"
#: :func:`fresh` names: ``NAME.partial-XXXXXXXX`` being written, ``NAME.old-XXXXXXXX`` the folder
#: a :func:`swap_folder` replaces, until it is deleted.
PARTIAL_TAG = "partial"
OLD_TAG = "old"


def partial_path(path: Path, suffix: str = PARTIAL_SUFFIX) -> Path:
    """``path`` with ``suffix`` added to its name: where it is written until finished."""
    path = Path(path)
    return path.with_name(path.name + suffix)


@contextlib.contextmanager
def _renamed_into(tmp: Path, path: Path) -> Iterator[Path]:
    """Yield ``tmp``; when the block ends it replaces ``path`` in one rename. On an error
    ``tmp`` is removed and ``path`` is left as it was."""
    try:
        yield tmp
        os.replace(tmp, path)
    finally:
        tmp.unlink(missing_ok=True)


def replacing(path: Path, suffix: str = TMP_SUFFIX) -> contextlib.AbstractContextManager[Path]:
    """Yield the temporary path (``path`` + ``suffix``) to write ``path``'s content to; when
    the block ends, it replaces ``path`` in one rename. On an error the temporary file is
    removed and ``path`` is left as it was."""
    return _renamed_into(partial_path(path, suffix), Path(path))


def fresh(path: Path, tag: str, folder: bool = False) -> Path:
    """A new empty file (or folder) beside ``path``, named ``NAME.TAG-XXXXXXXX`` (random hex)
    and created exclusively: it is this process's alone, so no file or folder of anyone else's
    is ever written into or removed through it. Made with the umask's permissions (unlike
    :mod:`tempfile`'s private ones), so that it can be renamed into place as it is."""
    path = Path(path)
    while True:
        tmp = path.with_name(f"{path.name}.{tag}-{secrets.token_hex(4)}")
        try:
            if folder:
                os.mkdir(tmp, 0o777)
            else:
                os.close(os.open(tmp, os.O_CREAT | os.O_EXCL | os.O_WRONLY, 0o666))
            return tmp
        except FileExistsError:
            continue


def replacing_fresh(path: Path, tag: str = PARTIAL_TAG) -> contextlib.AbstractContextManager[Path]:
    """:func:`replacing` under a :func:`fresh` name: for files written among someone else's,
    where a fixed temporary name could be one of theirs."""
    return _renamed_into(fresh(path, tag), Path(path))


def swap_folder(new: Path, path: Path) -> None:
    """Put the folder ``new`` (beside ``path``: one filesystem) at ``path``. An existing ``path``
    is first moved aside to a :func:`fresh` ``PATH.old-XXXXXXXX``, ``new`` is moved in, and only
    then is the old folder deleted; if ``new`` cannot be moved in, the old folder goes back.
    Killed between the two renames, the old folder is kept under its ``.old-`` name."""
    new, path = Path(new), Path(path)
    if not path.exists():
        os.replace(new, path)
        return
    aside = fresh(path, OLD_TAG, folder=True)
    try:
        os.replace(path, aside)  # onto the empty folder just made for it
    except BaseException:
        aside.rmdir()
        raise
    try:
        os.replace(new, path)
    except BaseException:
        os.replace(aside, path)
        raise
    shutil.rmtree(aside)


def write_bytes(path: Path, data: bytes) -> None:
    """Write ``data`` to ``path`` whole or not at all (through a :func:`fresh` name: a user's
    ``NAME.tmp`` beside it is never touched)."""
    with replacing_fresh(Path(path), TMP_SUFFIX.lstrip(".")) as tmp:
        tmp.write_bytes(data)


def write_text(path: Path, text: str) -> None:
    """Write ``text`` (UTF-8) to ``path`` whole or not at all."""
    write_bytes(path, text.encode())
