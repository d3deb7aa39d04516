"""What a command's file arguments name: files, folders, manifests, globs and URIs, read in one
place for every command and :func:`open_dataset`.

Example:
    >>> import pathlib, tempfile
    >>> from cfdata import RecordConfig, record
    >>> tmp = pathlib.Path(tempfile.mkdtemp())
    >>> (cf_file,) = record(RecordConfig(count=3, horizon=8, seed=7, out=tmp / "cf.mcap"))
    >>> from cfdata import open_dataset
    >>> ds = open_dataset(cf_file)  # a manifest gives every shard, in item order
    >>> len(ds), ds.triplet(0).ab.shape
    (3, (8, 56))
"""

from __future__ import annotations

import glob
from pathlib import Path

from cfdata.base.errors import RecordingNotFoundError
from cfdata.datasets.manifest import is_manifest, shard_files
from cfdata.datasets.remote import fetch, is_uri


def expand(patterns: list[str | Path]) -> list[Path]:
    """The recording files that ``patterns`` name, in order and without repeats: files, folders
    (their ``*.mcap``), manifests (their shards, in item order), globs (expanded here when the
    shell did not) and URIs (fetched into the local cache, :mod:`cfdata.datasets.remote`). The one
    reading of file arguments for every command and :func:`open_dataset`."""
    return list(expand_sources(patterns))


def expand_sources(patterns: list[str | Path]) -> dict[Path, Path | None]:
    """:func:`expand`'s files, each with the manifest that named it (``None`` for a file named
    otherwise), in the same order."""
    out: list[tuple[Path, Path | None]] = []
    for p in patterns:
        path = fetch(p) if is_uri(p) else Path(p)
        if path.is_dir():
            found = [(f, None) for f in sorted(path.glob("*.mcap"))]
        elif is_manifest(path) and path.exists():
            found = [(f, path) for f in shard_files(path)]
        elif path.exists():
            found = [(path, None)]
        else:
            found = [
                f
                for m in sorted(Path(m) for m in glob.glob(str(p)))
                for f in ([(s, m) for s in shard_files(m)] if is_manifest(m) else [(m, None)])
            ]
        if not found and path.is_dir():
            raise RecordingNotFoundError(f"{p}: a folder without *.mcap recordings")
        if not found and not glob.has_magic(str(p)):
            raise RecordingNotFoundError(f"{p}: no such recording")
        if not found:
            raise RecordingNotFoundError(f"no recordings match {str(p)!r}")
        out.extend(found)
    if not out:
        raise RecordingNotFoundError("no recordings given")
    sources: dict[Path, Path | None] = {}
    for f, m in out:
        sources.setdefault(f, m)
    return sources


def open_dataset(path: Path | str | list):
    """One :class:`cfdata.datasets.dataset.Dataset` over what ``path`` names (a file, glob, folder,
    manifest or URI, or a list of them; see :func:`expand`)."""
    # mcap, numpy: imported where used, not at start-up
    from cfdata.datasets.dataset import Dataset
    from cfdata.format.reader import open_recording

    paths = path if isinstance(path, list | tuple) else [path]
    return Dataset([open_recording(f) for f in expand(paths)])
