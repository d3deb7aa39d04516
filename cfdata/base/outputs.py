"""Output paths checked before any work starts, so that no recording, fit or evaluation is
thrown away at its end because its output cannot be written.

Example:
    >>> import pathlib, tempfile
    >>> tmp = pathlib.Path(tempfile.mkdtemp())
    >>> from cfdata.base.errors import OutputError
    >>> from cfdata.base.outputs import check_file, check_folder
    >>> check_file(tmp / "viz.rrd", force=False, suffix=".rrd")  # a new file: fine
    >>> check_folder(tmp / "runs/eval/step-000050000")  # a folder that can be made: fine
    >>> try:
    ...     check_file(tmp / "viz.png", suffix=".rrd")
    ... except OutputError as exc:
    ...     print(type(exc).__name__)
    OutputError
"""

from __future__ import annotations

import contextlib
import os
from collections.abc import Iterator
from contextvars import ContextVar
from pathlib import Path

from cfdata.base import jsonfile
from cfdata.base.errors import OutputError

#: The folders :func:`make_folder` made inside the innermost :func:`tidy_on_refusal`.
_made: ContextVar[list[Path] | None] = ContextVar("cfdata_made_folders", default=None)


def make_folder(folder: Path) -> None:
    """``folder`` and its missing parents made (as ``mkdir -p``); inside
    :func:`tidy_on_refusal` those it made are remembered."""
    folder = Path(folder)
    missing = []
    up = folder
    while not up.exists() and up != up.parent:
        missing.append(up)
        up = up.parent
    folder.mkdir(parents=True, exist_ok=True)
    made = _made.get()
    if made is not None:
        made.extend(reversed(missing))


@contextlib.contextmanager
def tidy_on_refusal() -> Iterator[None]:
    """When the block fails, the folders :func:`make_folder` made in it (an output's folder,
    made by its check or its lock before the inputs were read) are removed again while they
    are empty, deepest first: a refused command leaves no empty folder behind. Nothing that
    holds a file is ever removed."""
    if _made.get() is not None:  # an outer block tidies
        yield
        return
    made: list[Path] = []
    token = _made.set(made)
    try:
        yield
    except Exception:
        for folder in reversed(made):
            with contextlib.suppress(OSError):
                folder.rmdir()  # only while empty
        raise
    finally:
        _made.reset(token)


def _writable(folder: Path, what: Path) -> None:
    try:
        make_folder(folder)
        probe = folder / f".write-test-{os.getpid()}"
        probe.touch()
        probe.unlink()
    except OSError as exc:
        raise OutputError(f"cannot write {what}: {exc.strerror}") from None


def check_folder(folder: Path) -> None:
    """``folder`` is, or can be made, a writable folder."""
    folder = Path(folder)
    if folder.exists() and not folder.is_dir():
        raise OutputError(f"{folder} is a file, not a folder")
    _writable(folder, folder)


def check_output_folder(folder: Path) -> None:
    """``folder`` can become the output folder, without creating anything: not a file, writable
    if it exists, else its nearest existing parent a writable folder (a command that must not
    leave an empty folder behind on bad input checks this first and creates the folder later)."""
    folder = Path(folder)
    if folder.exists():
        if not folder.is_dir():
            raise OutputError(f"{folder} is a file, not a folder")
        if not os.access(folder, os.W_OK):
            raise OutputError(f"cannot write {folder}: it is not writable")
        return
    parent = folder.parent
    while not parent.exists() and parent != parent.parent:
        parent = parent.parent
    if not parent.is_dir():
        raise OutputError(f"cannot write {folder}: {parent} is a file")
    if not os.access(parent, os.W_OK):
        raise OutputError(f"cannot write {folder}: {parent} is not writable")


def check_file(path: Path, force: bool = False, suffix: str | None = None) -> None:
    """``path`` can be written as a file: the suffix asked for, not a folder, not an existing
    file unless ``force``, and its folder writable."""
    path = Path(path)
    if suffix is not None and path.suffix != suffix:
        raise OutputError(f"{path}: the output must be a {suffix} file")
    if path.is_dir():
        raise OutputError(f"{path} is a folder, not a file")
    if path.exists() and not force:
        raise OutputError(f"{path} exists; pass --force to overwrite it")
    _writable(path.parent, path)


def move_aside(folder: Path) -> Path:
    """``--force`` on a folder of results (a fit, a run): it moves to ``FOLDER.replaced-N``,
    nothing is deleted and nothing of it is resumed by mistake under the new settings."""
    folder = Path(folder)
    k = 1
    while (aside := folder.with_name(f"{folder.name}.replaced-{k}")).exists():
        k += 1
    os.replace(folder, aside)
    return aside


#: The file in a folder the toolkit wrote (an export) that lists what it wrote there.
MARKER = ".cfdata-written.json"


def _files(folder: Path) -> set[str]:
    return {p.relative_to(folder).as_posix() for p in folder.rglob("*") if not p.is_dir()} - {
        MARKER
    }


def mark_written(folder: Path, tool: str) -> None:
    """Record in ``folder`` every file in it as written by ``tool`` (before it is renamed into
    place), so that a later ``--force`` knows what it may replace."""

    jsonfile.write(Path(folder) / MARKER, {"tool": tool, "files": sorted(_files(Path(folder)))})


def check_replaceable(folder: Path, force: bool) -> None:
    """``folder`` may be written: it does not exist, or ``force`` is given and it holds exactly
    what the toolkit wrote there (its :data:`MARKER` lists every file). A folder without the
    marker, or with anything else in it, is never replaced."""

    folder = Path(folder)
    if not folder.exists():
        return
    if not folder.is_dir():
        raise OutputError(f"{folder} is a file, not a folder")
    if not force:
        raise OutputError(f"{folder} exists; pass --force to replace it")
    try:
        written = set(jsonfile.read(folder / MARKER)["files"])
    except (OSError, ValueError, KeyError, TypeError):
        raise OutputError(
            f"{folder} was not written by this toolkit (no {MARKER}); --force replaces only an "
            "earlier export: choose another --out"
        ) from None
    extra = sorted(_files(folder) - written)
    if extra:
        shown = ", ".join(extra[:3]) + (", ..." if len(extra) > 3 else "")
        raise OutputError(
            f"{folder} holds files the toolkit did not write ({shown}); --force never deletes "
            "them: move them away or choose another --out"
        )
