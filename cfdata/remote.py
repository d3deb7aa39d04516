"""Recordings on any filesystem ``pyarrow.fs`` reaches: object stores (``s3://``, ``gs://``,
``abfs://``), ``hdfs://``, or ``file://`` paths.

``cfdata record --upload URI``: each shard is written where its worker runs (``--out``, a
node-local path on a cluster) and, once complete, copied by that worker to ``URI`` under a
``.partial`` name and moved to its final name, so a retried shard never leaves a half copy under
the final name; the manifest follows from the driver. ``cfdata fetch URI`` (and
:func:`cfdata.open_dataset` given a URI) copies a manifest and its shards back into a local
folder, where every reader opens them. Credentials are pyarrow's (environment, config files).

Example:
    recordings = open_dataset("s3://bucket/push.manifest.json")  # fetched to the local cache
"""

from __future__ import annotations

import hashlib
import json
import os
from pathlib import Path

from cfdata.errors import ConfigError
from cfdata.manifest import is_manifest

#: How a destination names its filesystem.
SCHEMES = ("s3://", "gs://", "gcs://", "abfs://", "abfss://", "hdfs://", "viewfs://", "file://")


def is_uri(text: str | Path) -> bool:
    return isinstance(text, str) and text.startswith(SCHEMES)


def _fs(uri: str):
    """``(filesystem, path)`` of ``uri``; anything pyarrow cannot open is a ConfigError."""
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
    import pyarrow.fs

    fs, root = _fs(uri)
    try:
        fs.create_dir(root, recursive=True)
        for name in names:
            info = fs.get_file_info(f"{root}/{name}")
            if info.type != pyarrow.fs.FileType.NotFound and not force:
                raise ConfigError(f"{join(uri, name)} already exists (use --force to overwrite)")
        probe = f"{root}/.cfdata-write-probe"
        with fs.open_output_stream(probe) as f:
            f.write(b"")
        fs.delete_file(probe)
    except (OSError, pyarrow.ArrowException) as exc:
        raise ConfigError(f"cannot write to {uri}: {_why(exc)}") from None


def upload(local: Path, uri: str) -> str:
    """Copy ``local`` into the folder ``uri`` (as ``.partial``, then moved); its URI."""
    import pyarrow
    import pyarrow.fs

    fs, root = _fs(uri)
    final, partial = f"{root}/{local.name}", f"{root}/{local.name}.partial"
    try:
        fs.create_dir(root, recursive=True)
        pyarrow.fs.copy_files(str(local), partial, destination_filesystem=fs)
        fs.move(partial, final)
    except (OSError, pyarrow.ArrowException) as exc:
        raise ConfigError(f"cannot upload {local.name} to {uri}: {_why(exc)}") from None
    return join(uri, local.name)


def fetch(uri: str, folder: Path | None = None) -> Path:
    """Copy the manifest (or single recording) ``uri`` and its shards into ``folder`` (default:
    a folder of the cache named after ``uri``); the local path of what ``uri`` names.

    A file already there with the size of its source is kept (fetched before). In ``folder``, a
    file of another size is never overwritten (one line); in the cache it is replaced."""
    import pyarrow
    import pyarrow.fs

    if not is_uri(uri):
        raise ConfigError(f"{uri!r} is not a URI ({', '.join(SCHEMES)})")
    fs, path = _fs(uri)
    cached = folder is None
    folder = _cache(uri) if cached else Path(folder)
    folder.mkdir(parents=True, exist_ok=True)
    parent, name = path.rsplit("/", 1) if "/" in path else ("", path)
    try:
        names = [name]
        if is_manifest(Path(name)):
            with fs.open_input_stream(path) as f:
                manifest = json.loads(f.read())
            names += [s["file"] for s in manifest["shards"]]
        for n in names:
            src = f"{parent}/{n}" if parent else n
            info = fs.get_file_info(src)
            if info.type == pyarrow.fs.FileType.NotFound:
                raise ConfigError(f"{uri} names {n}, which is not there")
            dst = folder / n
            if dst.is_file() and dst.stat().st_size == info.size:
                continue
            if dst.exists() and not cached:
                raise ConfigError(f"{dst} exists and differs from {join(uri, n)}; fetch elsewhere")
            tmp = dst.with_name(dst.name + ".partial")
            pyarrow.fs.copy_files(src, str(tmp), source_filesystem=fs)
            os.replace(tmp, dst)
    except (OSError, pyarrow.ArrowException) as exc:
        raise ConfigError(f"cannot fetch {uri}: {_why(exc)}") from None
    except (ValueError, KeyError, TypeError):
        raise ConfigError(f"{uri}: not a readable cfdata manifest") from None
    return folder / name


def _cache(uri: str) -> Path:
    root = Path(os.environ.get("CFDATA_CACHE", Path.home() / ".cache" / "causalcf" / "remote"))
    return root / hashlib.sha1(uri.encode()).hexdigest()[:16]


def _why(exc: BaseException) -> str:
    if isinstance(exc, OSError) and exc.strerror:
        return exc.strerror
    text = str(exc).strip()
    return text.splitlines()[0] if text else type(exc).__name__
