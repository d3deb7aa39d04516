"""Recordings on any filesystem ``pyarrow.fs`` reaches: object stores (``s3://``, ``gs://``,
``abfs://``), ``hdfs://``, or ``file://`` paths.

``cfdata record --upload URI``: each shard is written where its worker runs (``--out``, a
node-local path on a cluster) and, once complete, copied by that worker to ``URI`` under a
``.partial`` name and moved to its final name, so a retried shard never leaves a half copy under
the final name; the manifest follows from the driver. ``cfdata fetch URI`` (and
:func:`cfdata.open_dataset` given a URI) copies a manifest and its shards back into a local
folder, where every reader opens them. Credentials are pyarrow's (environment, config files).

Example:
    >>> import pathlib, tempfile
    >>> from cfdata import RecordConfig, record
    >>> tmp = pathlib.Path(tempfile.mkdtemp())
    >>> (cf_file,) = record(RecordConfig(count=3, horizon=8, seed=7, out=tmp / "cf.mcap"))
    >>> from cfdata.datasets.remote import fetch, upload
    >>> bucket = f"file://{tmp}/bucket"  # s3://bucket/... takes the same path
    >>> uri = upload(cf_file, bucket)  # what `cfdata record --upload` does with each shard
    >>> local = fetch(uri, tmp / "fetched")  # what open_dataset(uri) does first
    >>> local.name, local.read_bytes() == cf_file.read_bytes()
    ('cf.mcap', True)
"""

from __future__ import annotations

import contextlib
import hashlib
import json
import os
from pathlib import Path

from cfdata.base.atomic import PARTIAL_SUFFIX, replacing_fresh, write_text
from cfdata.base.cachedir import cache_root
from cfdata.base.errors import (
    ConfigError,
    CorruptRecordingError,
    OutputError,
    RecordingError,
    RecordingNotFoundError,
)
from cfdata.base.lock import output_lock
from cfdata.base.outputs import check_output_folder
from cfdata.datasets.manifest import is_manifest, sha256_file, shard_name

#: How a destination names its filesystem.
SCHEMES = ("s3://", "gs://", "gcs://", "abfs://", "abfss://", "hdfs://", "viewfs://", "file://")


def is_uri(text: str | Path) -> bool:
    return isinstance(text, str) and text.startswith(SCHEMES)


def _fs(uri: str):
    """``(filesystem, path)`` of ``uri``; anything pyarrow cannot open is a ConfigError."""
    # pyarrow, numpy: imported where used, not at start-up
    import pyarrow.fs

    try:
        return pyarrow.fs.FileSystem.from_uri(uri)
    except (ValueError, OSError, pyarrow.ArrowException) as exc:
        raise ConfigError(f"cannot open {uri}: {_why(exc)}") from None


def join(uri: str, name: str) -> str:
    return uri.rstrip("/") + "/" + name


def check_destination(uri: str, names: list[str], force: bool) -> None:
    """The folder ``uri`` can be written (a probe file is written and removed) and holds none of
    ``names`` unless ``force``."""
    # pyarrow, numpy: imported where used, not at start-up
    import pyarrow.fs

    fs, root = _fs(uri)
    try:
        fs.create_dir(root, recursive=True)
        for name in names:
            info = fs.get_file_info(f"{root}/{name}")
            if info.type != pyarrow.fs.FileType.NotFound and not force:
                raise OutputError(f"{join(uri, name)} already exists (use --force to overwrite)")
        probe = f"{root}/.cfdata-write-probe"
        with fs.open_output_stream(probe) as f:
            f.write(b"")
        fs.delete_file(probe)
    except (OSError, pyarrow.ArrowException) as exc:
        raise OutputError(f"cannot write to {uri}: {_why(exc)}") from None


def upload(local: Path, uri: str) -> str:
    """Copy ``local`` into the folder ``uri`` (as ``.partial``, then moved); its URI."""
    # pyarrow, numpy: imported where used, not at start-up
    import pyarrow
    import pyarrow.fs

    fs, root = _fs(uri)
    final = f"{root}/{local.name}"
    partial = f"{root}/{local.name}{PARTIAL_SUFFIX}"
    try:
        fs.create_dir(root, recursive=True)
        pyarrow.fs.copy_files(str(local), partial, destination_filesystem=fs)
        fs.move(partial, final)
    except (OSError, pyarrow.ArrowException) as exc:
        raise OutputError(f"cannot upload {local.name} to {uri}: {_why(exc)}") from None
    return join(uri, local.name)


#: Beside fetched files: what each was fetched from (the source's size and mtime) and its hash.
FETCHED = ".cfdata-fetched.json"


def fetch(uri: str, folder: Path | None = None) -> Path:
    """Copy the manifest (or single recording) ``uri`` and its shards into ``folder`` (default:
    a folder of the cache named after ``uri``); the local path of what ``uri`` names.

    A file already there is kept only when its content is the source's: a shard's SHA-256
    against the one its manifest gives, the manifest against the one read from the source, a
    single recording against its hash when it was fetched from a source of the same size and
    mtime (and, for a file fetched by nobody, against the source's own content). In ``folder`` a
    differing file is never overwritten (one line); in the cache it is replaced. A copy whose
    hash is not the manifest's is refused. Every file is checked before any is written, each
    is copied under a fresh temporary name and renamed, and the manifest comes last, once
    every shard is in place; a refused fetch removes the files and folders it made."""
    # pyarrow, numpy: imported where used, not at start-up
    import pyarrow
    import pyarrow.fs

    if not is_uri(uri):
        raise ConfigError(f"{uri!r} is not a URI ({', '.join(SCHEMES)})")
    fs, path = _fs(uri)
    cached = folder is None
    folder = _cache(uri) if cached else Path(folder)
    check_output_folder(folder)
    try:
        missing = fs.get_file_info(path).type == pyarrow.fs.FileType.NotFound
    except (OSError, pyarrow.ArrowException) as exc:
        raise RecordingError(f"cannot fetch {uri}: {_why(exc)}") from None
    if missing:  # before anything is made here
        raise RecordingNotFoundError(f"{uri} is not there")
    made = _folders_to_make(folder)
    try:
        # one fetch into a folder at a time, the others waiting (loader workers share the cache)
        with output_lock(folder, wait=True):
            return _fetch_all(fs, uri, path, folder, cached)
    except BaseException:
        for f in made:  # deepest first; only those still empty (nothing of anyone else's)
            with contextlib.suppress(OSError):
                f.rmdir()
        raise


def _folders_to_make(folder: Path) -> list[Path]:
    """``folder`` and its ancestors that do not exist yet, deepest first."""
    out = []
    while not folder.exists() and folder != folder.parent:
        out.append(folder)
        folder = folder.parent
    return out


def _fetch_all(fs, uri: str, path: str, folder: Path, cached: bool) -> Path:
    # pyarrow, numpy: imported where used, not at start-up
    import pyarrow

    parent, name = path.rsplit("/", 1) if "/" in path else ("", path)
    fetched = _read_fetched(folder)
    base = uri.rsplit("/", 1)[0]  # the folder the manifest and its shards are in
    written: list[Path] = []
    try:
        data, files = _listing(fs, uri, path, name)
        folder.mkdir(parents=True, exist_ok=True)  # once the manifest is known to be sound
        sources = {n: f"{parent}/{n}" if parent else n for n in files}
        # every file checked before any is written: kept, to fetch, or refused
        plans = {
            n: _plan(fs, sources[n], folder / n, sha, fetched.get(n), cached, base)
            for n, sha in files.items()
        }
        if data is not None:
            plans[name] = _plan(fs, path, folder / name, _sha(data), None, cached, base)
        for n, sha in files.items():
            source, kept = plans[n]
            fetched[n] = kept or _copy(fs, sources[n], folder / n, sha, base, written, source)
        if data is not None:  # last: a manifest here names shards that are all here
            source, kept = plans[name]
            if kept is None:
                _put(folder / name, data, written)
            fetched[name] = kept or {"source": source, "sha256": _sha(data)}
    except (OSError, pyarrow.ArrowException) as exc:
        _remove(written)
        raise RecordingError(f"cannot fetch {uri}: {_why(exc)}") from None
    except (ValueError, KeyError, TypeError, AttributeError):
        _remove(written)
        raise CorruptRecordingError(f"{uri}: not a readable cfdata manifest") from None
    except BaseException:
        _remove(written)
        raise
    write_text(folder / FETCHED, json.dumps(fetched, indent=2, sort_keys=True))
    return folder / name


def _listing(fs, uri: str, path: str, name: str) -> tuple[bytes | None, dict[str, str | None]]:
    """The manifest's bytes (``None`` for a single recording) and the recording files to fetch,
    each with the SHA-256 its manifest gives."""
    if not is_manifest(Path(name)):
        return None, {name: None}
    with fs.open_input_stream(path) as f:
        data = f.read()
    manifest = json.loads(data)
    return data, {shard_name(s["file"], uri): s.get("sha256") for s in manifest["shards"]}


def _plan(fs, src: str, dst: Path, sha: str | None, record, cached: bool, base: str):
    """``(source, entry)``: the source's size and mtime, and ``dst``'s :data:`FETCHED` entry
    when ``dst`` already holds the source's content (``None``: to fetch). A differing ``dst``
    outside the cache is refused."""
    # pyarrow, numpy: imported where used, not at start-up
    import pyarrow.fs

    info = fs.get_file_info(src)
    if info.type == pyarrow.fs.FileType.NotFound:
        raise RecordingNotFoundError(f"{join(base, dst.name)} is not there")
    source = {"size": info.size, "mtime_ns": info.mtime_ns}
    if not dst.is_file():
        return source, None
    local = sha256_file(dst)
    if sha is not None:
        same = local == sha
    elif record is not None and record.get("source") == source:
        same = local == record.get("sha256")
    else:
        same = local == _stream_sha256(fs, src)
    if same:
        return source, {"source": source, "sha256": local}
    if not cached:
        raise OutputError(f"{dst} exists and differs from {join(base, dst.name)}; fetch elsewhere")
    return source, None


def _copy(fs, src: str, dst: Path, sha: str | None, base: str, written: list, source) -> dict:
    """Copy ``src`` to ``dst`` under a fresh temporary name, its hash checked; its
    :data:`FETCHED` entry. ``dst`` joins ``written`` when it did not exist before."""
    # pyarrow, numpy: imported where used, not at start-up
    import pyarrow.fs

    new = not dst.exists()
    with replacing_fresh(dst) as tmp:
        pyarrow.fs.copy_files(src, str(tmp), source_filesystem=fs)
        digest = sha256_file(tmp)
        if sha is not None and digest != sha:
            raise CorruptRecordingError(
                f"{join(base, dst.name)} does not match the SHA-256 its manifest gives"
            )
    if new:
        written.append(dst)
    return {"source": source, "sha256": digest}


def _put(dst: Path, data: bytes, written: list[Path]) -> None:
    new = not dst.exists()
    with replacing_fresh(dst) as tmp:
        tmp.write_bytes(data)
    if new:
        written.append(dst)


def _remove(written: list[Path]) -> None:
    """The files a refused fetch wrote where there were none."""
    for f in written:
        f.unlink(missing_ok=True)


def _sha(data: bytes) -> str:
    return hashlib.sha256(data).hexdigest()


def _stream_sha256(fs, src: str) -> str:
    digest = hashlib.sha256()
    with fs.open_input_stream(src) as f:
        for block in iter(lambda: f.read(1 << 20), b""):
            digest.update(block)
    return digest.hexdigest()


def _read_fetched(folder: Path) -> dict:
    try:
        data = json.loads((folder / FETCHED).read_text())
    except (OSError, ValueError):
        return {}
    return data if isinstance(data, dict) else {}


def _cache(uri: str) -> Path:

    root = Path(os.environ.get("CFDATA_CACHE") or cache_root() / "remote")
    return root / hashlib.sha1(uri.encode()).hexdigest()[:16]


def _why(exc: BaseException) -> str:
    if isinstance(exc, OSError) and exc.strerror:
        return exc.strerror
    text = str(exc).strip()
    return text.splitlines()[0] if text else type(exc).__name__
