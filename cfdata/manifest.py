"""The manifest of a sharded recording: which shard files make it and which items each holds,
so that a sharded dataset is read as one (``cfdata info``, ``cfmodels fit``,
:func:`open_dataset`).

``NAME.manifest.json`` beside the shards (``NAME-01of04.mcap`` ...), written once every shard is
complete, whatever the backend (local processes or Ray). Shard paths are relative to it.

Example:
    recordings = open_dataset("recordings/push.manifest.json")  # every shard, in item order
"""

from __future__ import annotations

import json
from pathlib import Path

from cfdata import jsonfile
from cfdata.errors import ConfigError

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
    import hashlib

    digest = hashlib.sha256()
    with open(path, "rb") as f:
        for block in iter(lambda: f.read(1 << 20), b""):
            digest.update(block)
    return digest.hexdigest()


def write_manifest(out: Path, shards: list[Path], items: list[range], config: dict) -> Path:
    path = manifest_path(out)
    jsonfile.write(path, {
        "manifest_version": MANIFEST_VERSION,
        "count": sum(len(r) for r in items),
        "shards": [
            {
                "file": Path(s).name, "first_item": r.start, "item_count": len(r),
                "sha256": sha256_file(Path(s)),
            }
            for s, r in zip(shards, items, strict=True)
        ],
        "config": config,
    })  # fmt: skip
    return path


def shard_files(path: Path) -> list[Path]:
    """The shard files a manifest names, in item order; a missing one is a one-line error."""
    path = Path(path)
    try:
        obj = json.loads(path.read_text())
        entries = sorted(obj["shards"], key=lambda s: s["first_item"])
        files = [path.parent / s["file"] for s in entries]
    except (OSError, ValueError, KeyError, TypeError):
        raise ConfigError(f"{path}: not a readable cfdata manifest") from None
    missing = [f.name for f in files if not f.is_file()]
    if missing:
        raise ConfigError(f"{path} names missing shards: {', '.join(missing)}")
    return files


def expand(paths: list[Path]) -> list[Path]:
    """``paths`` with every manifest replaced by its shard files."""
    out: list[Path] = []
    for p in map(Path, paths):
        out.extend(shard_files(p) if is_manifest(p) else [p])
    return out


def open_dataset(path: Path | str) -> list:
    """The recordings of a manifest (or one recording), in item order. A URI (``s3://...``,
    :mod:`cfdata.remote`) is fetched into the local cache first."""
    from cfdata.reader import open_recording
    from cfdata.remote import fetch, is_uri

    local = fetch(path) if is_uri(path) else Path(path)
    return [open_recording(f) for f in expand([local])]
