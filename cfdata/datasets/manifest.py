"""The manifest of a sharded recording: which shard files make it and which items each holds,
so that a sharded dataset is read as one (``cfdata info``, ``cfmodels fit``,
:func:`open_dataset`).

``NAME.manifest.json`` beside the shards (``NAME-01of04.mcap`` ...), written once every shard is
complete, whatever the backend (local processes or Ray). Shard paths are relative to it; each
shard's entry gives its items, its SHA-256 and its size (:func:`shard_problems`, what
``cfdata validate`` checks).
"""

from __future__ import annotations

import hashlib
import json
from pathlib import Path

from cfdata.base import jsonfile
from cfdata.base.errors import CorruptRecordingError, RecordingNotFoundError

MANIFEST_VERSION = 1
SUFFIX = ".manifest.json"


def manifest_path(out: Path) -> Path:
    """The manifest of the recording ``out`` (``x.mcap`` -> ``x.manifest.json``)."""
    out = Path(out)
    return out.with_name(out.name.removesuffix(".mcap") + SUFFIX)


def is_manifest(path: Path) -> bool:
    return Path(path).name.endswith(SUFFIX)


def sha256_file(path: Path) -> str:
    """Hex SHA-256 of a file's content (read in 1 MiB blocks)."""

    digest = hashlib.sha256()
    with open(path, "rb") as f:
        for block in iter(lambda: f.read(1 << 20), b""):
            digest.update(block)
    return digest.hexdigest()


def write_manifest(out: Path, shards: list[Path], items: list[range], config: dict) -> Path:
    path = manifest_path(out)
    jsonfile.write(
        path,
        {
            "manifest_version": MANIFEST_VERSION,
            "count": sum(len(r) for r in items),
            "shards": [
                {
                    "file": Path(s).name,
                    "first_item": r.start,
                    "item_count": len(r),
                    "sha256": sha256_file(Path(s)),
                    "size": Path(s).stat().st_size,
                }
                for s, r in zip(shards, items, strict=True)
            ],
            "config": config,
        },
    )
    return path


def shard_name(name, manifest) -> str:
    """A shard's file name as a manifest gives it: a plain name beside the manifest, never a path
    (``../x.mcap`` or ``/etc/x`` would read or write outside its folder)."""
    if not isinstance(name, str) or not name or Path(name).name != name or name in (".", ".."):
        raise CorruptRecordingError(f"{manifest}: names the shard {name!r}, not a file beside it")
    return name


def _entries(path: Path) -> list[dict]:
    """The shard entries of the manifest ``path``, in item order, their names checked."""
    try:
        obj = json.loads(path.read_text())
        entries = sorted(obj["shards"], key=lambda s: s["first_item"])
        for s in entries:
            shard_name(s["file"], path)
    except (OSError, ValueError, KeyError, TypeError):
        raise CorruptRecordingError(f"{path}: not a readable cfdata manifest") from None
    return entries


def shard_files(path: Path) -> list[Path]:
    """The shard files a manifest names, in item order; a missing one is a one-line error."""
    path = Path(path)
    files = [path.parent / s["file"] for s in _entries(path)]
    missing = [f.name for f in files if not f.is_file()]
    if missing:
        raise RecordingNotFoundError(f"{path} names missing shards: {', '.join(missing)}")
    return files


def shard_problems(manifest: Path, shard: Path) -> list[str]:
    """How the file ``shard`` differs from what ``manifest`` gives for it: its size and its
    SHA-256 (a shard of a manifest older than sizes is checked on its hash alone)."""
    manifest, shard = Path(manifest), Path(shard)
    entry = next((s for s in _entries(manifest) if s["file"] == shard.name), None)
    if entry is None:
        return [f"{manifest.name} does not name {shard.name}"]
    size = entry.get("size")
    sha = entry.get("sha256")
    actual = shard.stat().st_size
    if size is not None and actual != size:
        return [f"{actual} bytes, but {manifest.name} gives {size}"]
    if sha is not None and sha256_file(shard) != sha:
        return [f"its SHA-256 is not the one {manifest.name} gives"]
    return []
