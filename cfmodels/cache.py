"""A columnar cache of a recording's triplets: MCAP is decoded once per file content.

Each recording becomes one Arrow IPC file (one record batch, uncompressed) named by a hash of the
recording's bytes and of the cache format, so a changed file gets a new entry and an unchanged
one is memory-mapped without decoding a single MCAP message.

Columns: ``triplet``, ``seed`` (int64), ``target`` (string), ``ab`` (T*D float32), ``c``
(D float32), ``d`` ((T-1)*D float32), and ``confounder.NAME`` (width float64) per confounder.
"""

from __future__ import annotations

import hashlib
import json
import os
from dataclasses import dataclass
from pathlib import Path

import numpy as np
import pyarrow as pa

from cfdata import schema
from cfdata.errors import RecordingNotFoundError
from cfmodels.errors import DatasetError

#: Bumped whenever the columns change; part of every key.
CACHE_VERSION = 1
CONFOUNDER_PREFIX = "confounder."


def default_cache_dir() -> Path:
    """``$CFMODELS_CACHE``, else ``~/.cache/causalcf/triplets``."""
    env = os.environ.get("CFMODELS_CACHE")
    return Path(env) if env else Path.home() / ".cache" / "causalcf" / "triplets"


def content_key(path: Path) -> str:
    """Hash of the file's bytes, the cache version and the recording schema version."""
    h = hashlib.blake2b(digest_size=16)
    h.update(f"cfmodels-cache-{CACHE_VERSION}-schema-{schema.SCHEMA_VERSION}".encode())
    with open(path, "rb") as f:
        while chunk := f.read(1 << 20):
            h.update(chunk)
    return h.hexdigest()


@dataclass(frozen=True)
class TripletArrays:
    """The triplets of one recording as arrays (views of the memory-mapped cache).

    Shapes: ``ab`` (N, T, D), ``c`` (N, D), ``d`` (N, T-1, D) float32; ``triplet``, ``seed``
    (N,); ``confounders[name]`` (N, width) float64. ``meta``: task, mode, factual, layout (JSON
    text), horizon, source.
    """

    ab: np.ndarray
    c: np.ndarray
    d: np.ndarray
    triplet: np.ndarray
    seed: np.ndarray
    target: list[str]
    confounders: dict[str, np.ndarray]
    meta: dict[str, str]
    cache_hit: bool = False

    def __len__(self) -> int:
        return len(self.triplet)


def _decode(path: Path) -> pa.Table:
    from cfdata.reader import open_recording

    rec = open_recording(path)
    triplets = list(rec.triplets())
    if not triplets:
        raise DatasetError(
            f"{path}: no triplets ({rec.mode} recording); record with --mode counterfactual "
            "or --mode paper"
        )
    t, dim = triplets[0].ab.shape
    if any(x.ab.shape != (t, dim) or x.d.shape != (t - 1, dim) for x in triplets):
        raise DatasetError(f"{path}: triplets of different lengths in one recording")
    names = sorted({k for x in triplets for k in x.confounders})
    columns = {
        "triplet": pa.array([x.index for x in triplets], pa.int64()),
        "seed": pa.array([x.seed for x in triplets], pa.uint64()),
        "target": pa.array(
            [x.intervention.intervention.target.value if x.intervention else "" for x in triplets]
        ),
        "ab": _fixed([x.ab for x in triplets], np.float32),
        "c": _fixed([x.c for x in triplets], np.float32),
        "d": _fixed([x.d for x in triplets], np.float32),
    }
    for name in names:
        widths = {len(x.confounders.get(name, ())) for x in triplets}
        if len(widths) != 1 or 0 in widths:
            raise DatasetError(f"{path}: confounder {name} is not recorded for every triplet")
        columns[CONFOUNDER_PREFIX + name] = _fixed(
            [np.asarray(x.confounders[name]) for x in triplets], np.float64
        )
    config = rec.header_json("config")
    meta = {
        "task": rec.task,
        "mode": rec.mode,
        "factual": str(config.get("factual", "")),
        "layout": rec.header["observation_layout"],
        "horizon": str(t),
        "source": str(path),
    }
    return pa.table(columns).replace_schema_metadata(meta)


def _fixed(rows: list[np.ndarray], dtype) -> pa.FixedSizeListArray:
    flat = np.stack(rows).astype(dtype).reshape(len(rows), -1)
    return pa.FixedSizeListArray.from_arrays(pa.array(flat.ravel()), flat.shape[1])


def _write(table: pa.Table, out: Path) -> None:
    out.parent.mkdir(parents=True, exist_ok=True)
    tmp = out.with_name(f"{out.name}.{os.getpid()}.tmp")
    with pa.OSFile(str(tmp), "wb") as sink, pa.ipc.new_file(sink, table.schema) as w:
        w.write_table(table, max_chunksize=max(len(table), 1))
    os.replace(tmp, out)


def _column(table: pa.Table, name: str, shape: tuple[int, ...]) -> np.ndarray:
    col = table.column(name).combine_chunks()
    return col.values.to_numpy(zero_copy_only=True).reshape(len(table), *shape)


def load(path: str | Path, cache_dir: Path | None = None) -> TripletArrays:
    """The triplets of ``path``, decoded once and memory-mapped afterwards."""
    path = Path(path)
    cache_dir = cache_dir or default_cache_dir()
    if not path.is_file():
        raise RecordingNotFoundError(f"{path}: no such recording")
    entry = cache_dir / f"{content_key(path)}.arrow"
    hit = entry.is_file()
    if not hit:
        _write(_decode(path), entry)
    try:
        table = pa.ipc.open_file(pa.memory_map(str(entry), "r")).read_all()
    except (pa.ArrowInvalid, OSError):  # a damaged entry: rebuild it
        _write(_decode(path), entry)
        table, hit = pa.ipc.open_file(pa.memory_map(str(entry), "r")).read_all(), False
    meta = {k.decode(): v.decode() for k, v in (table.schema.metadata or {}).items()}
    t = int(meta["horizon"])
    dim = int(json.loads(meta["layout"])["dim"])
    names = [n for n in table.column_names if n.startswith(CONFOUNDER_PREFIX)]
    return TripletArrays(
        ab=_column(table, "ab", (t, dim)),
        c=_column(table, "c", (dim,)),
        d=_column(table, "d", (t - 1, dim)),
        triplet=table.column("triplet").to_numpy(),
        seed=table.column("seed").to_numpy(),
        target=table.column("target").to_pylist(),
        confounders={n.removeprefix(CONFOUNDER_PREFIX): _column(table, n, (-1,)) for n in names},
        meta={**meta, "source": str(path)},
        cache_hit=hit,
    )
