"""A columnar cache of a recording's triplets: MCAP is decoded once per file content.

Each recording becomes one Arrow IPC file (one record batch, uncompressed) named by a hash of the
recording's bytes and of the cache format, so a changed file gets a new entry and an unchanged
one is memory-mapped without decoding a single MCAP message.

Columns: ``triplet``, ``seed`` (int64), ``target`` (string), ``ab`` (T*D float32), ``c``
(D float32), ``d`` ((T-1)*D float32), and ``confounder.NAME`` (width float64) per confounder.

An entry is trusted only after checking it: its metadata names the recording it was made from
(``recording_key``), its row count and a CRC of every column's bytes, and it holds every field
the loader reads (of its type) and every column (of its type and size: rows x T x D, within
the file); an entry that fails any check is rebuilt from the recording.
"""

from __future__ import annotations

import hashlib
import json
import os
import shutil
import zlib
from dataclasses import dataclass
from pathlib import Path

import numpy as np
import pyarrow as pa

from cfdata.base.atomic import replacing
from cfdata.base.cachedir import cache_root
from cfdata.base.errors import RecordingNotFoundError
from cfdata.base.outputs import check_folder
from cfdata.format import schema
from cfmodels.errors import DatasetError

#: Bumped whenever the columns change; part of every key.
CACHE_VERSION = 2
CONFOUNDER_PREFIX = "confounder."


def default_cache_dir() -> Path:
    """``$CFMODELS_CACHE``, else ``triplets`` in the user's cache folder
    (:func:`cfdata.base.cachedir.cache_root`: ``$XDG_CACHE_HOME/causalcf``)."""
    env = os.environ.get("CFMODELS_CACHE")
    return Path(env) if env else cache_root() / "triplets"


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


def _decode(path: Path, key: str) -> pa.Table:
    # mcap, lz4: imported where used, not at start-up
    from cfdata.format.reader import open_recording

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
    config = rec.header.config
    meta = {
        "recording_key": key,
        "rows": str(len(triplets)),
        "complete": str(rec.complete).lower(),
        "task": rec.task,
        "mode": rec.mode,
        "factual": str(config.get("factual", "")),
        "layout": json.dumps(rec.layout.to_json()),  # a record without blocks: pushing's
        "horizon": str(t),
        "source": str(path),
    }
    table = pa.table(columns)
    return table.replace_schema_metadata({**meta, "crc": str(_crc(table))})


def _crc(table: pa.Table) -> int:
    """CRC of every buffer of every column, in column order."""
    crc = 0
    for column in table.columns:
        for chunk in column.chunks:
            for buf in chunk.buffers():
                if buf is not None:
                    crc = zlib.crc32(memoryview(buf), crc)
    return crc


#: The metadata every entry holds: what :func:`load` and :mod:`cfmodels.dataset` read.
_META = (
    "recording_key",
    "rows",
    "crc",
    "complete",
    "task",
    "mode",
    "factual",
    "layout",
    "horizon",
    "source",
)
#: The columns beside the fixed-size ones (``ab``, ``c``, ``d`` and the confounders').
_PLAIN = {"triplet": pa.int64(), "seed": pa.uint64(), "target": pa.string()}


def _metadata(table: pa.Table) -> dict[str, str]:
    return {k.decode(): v.decode() for k, v in (table.schema.metadata or {}).items()}


def _shape(meta: dict[str, str]) -> tuple[int, int]:
    """(T, D): the horizon and the layout's dimension; ValueError, KeyError or TypeError where
    the metadata does not hold them."""
    t = int(meta["horizon"])
    layout = json.loads(meta["layout"])
    dim = layout["dim"] if isinstance(layout, dict) else None
    if type(dim) is not int or dim < 1 or t < 1:
        raise ValueError("no horizon and layout")
    return t, dim


def _fixed_fits(column: pa.ChunkedArray, rows: int, value_type, width: int | None) -> bool:
    """``rows`` rows of ``width`` values (any width of at least 1 when None) of ``value_type``,
    without nulls."""
    kind = column.type
    if not pa.types.is_fixed_size_list(kind) or kind.value_type != value_type:
        return False
    if (kind.list_size < 1) if width is None else (kind.list_size != width):
        return False
    if len(column) != rows:
        return False
    return all(  # chunk by chunk: the memory-mapped buffers are looked at, never copied
        chunk.null_count == 0 == chunk.values.null_count
        and len(chunk.values) == len(chunk) * kind.list_size
        for chunk in column.chunks
    )


def _columns_fit(table: pa.Table, meta: dict[str, str], size: int) -> bool:
    """Every column the loader reads, of its type and of rows x its width (T*D, D, (T-1)*D;
    a confounder's at least 1), no other column, every buffer as long as its values and the
    values no more bytes than the file holds."""
    rows, (t, dim) = int(meta["rows"]), _shape(meta)
    names = set(table.column_names)
    confounders = {n for n in names if n.startswith(CONFOUNDER_PREFIX)}
    fixed = {"ab": (pa.float32(), t * dim), "c": (pa.float32(), dim)}
    fixed["d"] = (pa.float32(), (t - 1) * dim)
    fixed.update({n: (pa.float64(), None) for n in confounders})
    if len(table) != rows or names != set(_PLAIN) | set(fixed):
        return False
    if any(table.schema.field(n).type != kind for n, kind in _PLAIN.items()):
        return False
    if not all(_fixed_fits(table.column(n), rows, *spec) for n, spec in fixed.items()):
        return False
    table.validate(full=True)  # ArrowInvalid where a buffer is shorter than its values
    kinds = [table.schema.field(n).type for n in fixed]
    return rows * sum(k.list_size * k.value_type.bit_width // 8 for k in kinds) <= size


def _trusted(table: pa.Table, key: str, size: int) -> bool:
    """The entry (of ``size`` bytes) was made from the recording ``key`` and is what the loader
    reads: every metadata field, of its type; every column, of its type and size (rows x T x
    D); the CRC of the columns. Anything else is an entry to rebuild, never an error."""
    try:
        meta = _metadata(table)
        if not all(k in meta for k in _META) or meta["complete"] not in ("true", "false"):
            return False
        return (
            meta["recording_key"] == key
            and _columns_fit(table, meta, size)
            and int(meta["crc"]) == _crc(table)
        )
    except (KeyError, ValueError, TypeError, pa.ArrowException):
        return False


def _fixed(rows: list[np.ndarray], dtype) -> pa.FixedSizeListArray:
    flat = np.stack(rows).astype(dtype).reshape(len(rows), -1)
    return pa.FixedSizeListArray.from_arrays(pa.array(flat.ravel()), flat.shape[1])


def _write(table: pa.Table, out: Path) -> None:
    out.parent.mkdir(parents=True, exist_ok=True)
    with (
        replacing(out, f".{os.getpid()}.tmp") as tmp,  # concurrent writers of one cache
        pa.OSFile(str(tmp), "wb") as sink,
        pa.ipc.new_file(sink, table.schema) as w,
    ):
        w.write_table(table, max_chunksize=max(len(table), 1))


def _column(table: pa.Table, name: str, shape: tuple[int, ...]) -> np.ndarray:
    col = table.column(name).combine_chunks()
    return col.values.to_numpy(zero_copy_only=True).reshape(len(table), *shape)


def _read(entry: Path, key: str) -> pa.Table | None:
    try:
        source = pa.memory_map(str(entry), "r")
        table = pa.ipc.open_file(source).read_all()
    except (pa.ArrowException, OSError):
        return None
    return table if _trusted(table, key, source.size()) else None


def load(
    path: str | Path, cache_dir: Path | None = None, allow_incomplete: bool = False
) -> TripletArrays:
    """The triplets of ``path``, decoded once and memory-mapped afterwards (every entry checked
    before use). A recording whose writer did not finish is refused unless
    ``allow_incomplete``."""
    path = Path(path)
    cache_dir = cache_dir or default_cache_dir()
    check_folder(cache_dir)  # --cache-dir: before any decoding
    if not path.is_file():
        raise RecordingNotFoundError(f"{path}: no such recording")
    key = content_key(path)
    entry = cache_dir / f"{key}.arrow"
    if entry.is_dir():  # not an entry: the cache is ours to rebuild
        shutil.rmtree(entry)
    table = _read(entry, key) if entry.is_file() else None
    hit = table is not None
    if table is None:  # missing or untrustworthy: (re)build it
        _write(_decode(path, key), entry)
        table = _read(entry, key)
        if table is None:
            raise DatasetError(f"{entry}: the cache entry just written does not check out")
    meta = _metadata(table)
    if meta["complete"] != "true" and not allow_incomplete:
        raise DatasetError(
            f"{path} is incomplete (its writer did not finish; {meta['rows']} complete "
            "triplets readable): recover it with `cfdata recover`, or pass --allow-incomplete"
        )
    t, dim = _shape(meta)  # checked by _trusted, as every column's size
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
