"""Many messages of one protobuf type that differ only in their numbers, serialised at once.

The protobuf library serialises a template message, filled by the same function that fills a
message one at a time (and every message of a short run), with every number set to a sentinel;
which bytes each number controls is found by serialising it again with that number alone
changed. A run of N messages is then the template repeated, each number's bytes written by numpy
for all N rows at once, where the library would fill and serialise N messages one by one (the
writer's per-step cost).

What the library writes is kept: field order, tags, lengths, strings. The one difference is that
a number equal to its default (0) is written where proto3 would leave it out; a reader decodes
the same message (tested against the library, and byte-identical to it when no number is 0).

A varint keeps its length only among values of the same encoded length, so rows are grouped by
the encoded lengths of their varints, one template per group (cached). A run of fewer than
``MIN_ROWS`` messages is serialised by the library one by one, with the same setter.
"""

from __future__ import annotations

import os
from collections.abc import Callable, Sequence

import numpy as np
from google.protobuf.message import Message

#: The kinds of number a stencil writes: fixed-width little-endian floats, and varints
#: (integers 0 <= v < 2**63 of uint32, uint64, int32 and int64 fields).
WIDTHS = {"double": 8, "float": 4, "varint": 0}
_DTYPES = {"double": "<f8", "float": "<f4"}

#: 2**7, 2**14, ..., 2**56: where a varint grows by a byte (int64 values reach 9 bytes)
_VARINT_STEPS = np.int64(1) << (7 * np.arange(1, 9, dtype=np.int64))

#: Up to this many varints a row's encoded lengths (1 to 9 bytes: 4 bits each) make one int64
_CODED_VARINTS = 15

#: Runs shorter than this are serialised by the library one message at a time: a stencil's
#: fixed cost per run (about 0.3 ms) is more than it saves on them (a 30-step triplet episode).
MIN_ROWS = 128
#: ``0`` writes recordings with mcap's own writer and protobuf's serialisation of each message
#: (the reference the fast paths are checked against); anything else, or unset, the fast paths.
FAST_WRITER_ENV = "CFDATA_FAST_WRITER"


def fast_writer() -> bool:
    """Whether recordings are written through the fast paths (this module's stencils and
    :class:`cfdata.format.mcap_writer.McapWriter`) or through the libraries alone."""
    return os.environ.get(FAST_WRITER_ENV, "1") != "0"


#: ``setter(msg)`` -> ``set_row(row)``: writes one row's numbers into ``msg`` (references to
#: its sub-messages taken once, as a loop over one reused message would).
Setter = Callable[[Message], Callable[[Sequence[float | int]], None]]


def varint_length(values: np.ndarray) -> np.ndarray:
    """(N,) non-negative integers -> (N,) their varint lengths in bytes (1 for 0)."""
    v = np.asarray(values, dtype=np.int64)
    if v.size and v.min() < 0:
        raise ValueError("a stencil writes varints of values >= 0 only")
    return 1 + np.searchsorted(_VARINT_STEPS, v, side="right")  # the steps at or below v


def varint_bytes(values: np.ndarray, length: int) -> np.ndarray:
    """(N,) non-negative integers, each of varint length ``length`` -> (N, length) uint8."""
    v = np.asarray(values, dtype=np.int64).astype(np.uint64)
    shifts = np.arange(length, dtype=np.uint64) * np.uint64(7)
    out = ((v[:, None] >> shifts) & np.uint64(0x7F)).astype(np.uint8)
    out[:, :-1] |= 0x80
    return out


def _sentinel(kind: str, length: int, which: int) -> float | int:
    """A value whose every encoded byte differs between ``which`` 0 and 1 (and none is 0)."""
    if kind == "varint":  # lower 7-bit groups 0x11 / 0x22, top group 1 / 2 (5 bytes fit int32)
        low = 0x11 * (which + 1)
        return sum(low << (7 * k) for k in range(length - 1)) + ((which + 1) << (7 * (length - 1)))
    return float(np.frombuffer(bytes([0x11 * (which + 1)]) * WIDTHS[kind], _DTYPES[kind])[0])


def _encode(kind: str, width: int, values: np.ndarray) -> np.ndarray:  # the template's check
    """(N,) numbers -> (N, width) uint8, as protobuf writes a number of ``kind``."""
    if kind == "varint":
        return varint_bytes(values, width)
    return np.ascontiguousarray(values, dtype=_DTYPES[kind]).view(np.uint8).reshape(-1, width)


def _gather(
    starts: list[np.ndarray], widths: list[int], kinds: Sequence[str]
) -> tuple[np.ndarray, np.ndarray]:
    """Where each byte of the numbers' encodings goes: laid side by side as :meth:`_Template.
    encode` lays them (the doubles, then the floats, then each varint, each kind in order),
    byte ``src[j]`` goes to byte ``dst[j]`` of the message, for every place of every number."""
    order = [i for kind in WIDTHS for i, k in enumerate(kinds) if k == kind]
    ends = np.cumsum([widths[i] for i in order]).tolist()
    offset = {i: end - widths[i] for i, end in zip(order, ends, strict=True)}
    dst = [(s[:, None] + np.arange(w)).ravel() for s, w in zip(starts, widths, strict=True)]
    src = [
        np.tile(np.arange(offset[i], offset[i] + widths[i]), len(s)) for i, s in enumerate(starts)
    ]
    return np.concatenate(dst), np.concatenate(src)


class _Template:
    """One group's template: its bytes and where each number's bytes lie in them."""

    def __init__(
        self, serialise: Callable[[list], bytes], kinds: Sequence[str], lengths: dict[int, int]
    ) -> None:
        self.widths = [WIDTHS[k] or lengths[i] for i, k in enumerate(kinds)]
        values = [_sentinel(k, w, 0) for k, w in zip(kinds, self.widths, strict=True)]
        base = np.frombuffer(serialise(values), np.uint8)
        self.base = base
        self.size = len(base)
        self.starts: list[np.ndarray] = []
        for i, (kind, width) in enumerate(zip(kinds, self.widths, strict=True)):
            other = np.frombuffer(
                serialise([*values[:i], _sentinel(kind, width, 1), *values[i + 1 :]]), np.uint8
            )
            if len(other) != len(base):
                raise ValueError(f"number {i} changes the message's length: not a {kind}")
            changed = np.flatnonzero(base != other)
            runs = changed.reshape(-1, width) if changed.size % width == 0 else None
            if runs is None or not runs.size or np.any(runs[:, -1] - runs[:, 0] != width - 1):
                raise ValueError(f"number {i} is not one {kind} of {width} bytes per place")
            # each place must hold the number's plain encoding (not zigzag, not a value that
            # set_row transformed): what encode writes there
            plain = _encode(kind, width, np.array([values[i]]))[0]
            if any(not np.array_equal(base[p : p + width], plain) for p in runs[:, 0].tolist()):
                raise ValueError(f"number {i} is not written as a plain {kind}")
            self.starts.append(runs[:, 0])
        self.dst, self.src = _gather(self.starts, self.widths, kinds)
        self.varint_widths = [w for k, w in zip(kinds, self.widths, strict=True) if k == "varint"]

    def encode(self, blocks: dict[str, np.ndarray]) -> np.ndarray:
        """The numbers by kind ({kind: (N, count)}, as :meth:`Stencil.encode` stacks them) ->
        (N, size) uint8, the N messages' bytes."""
        parts = [np.ascontiguousarray(blocks[k], dtype=_DTYPES[k]).view(np.uint8) for k in _DTYPES]
        parts += [
            varint_bytes(v, w) for v, w in zip(blocks["varint"].T, self.varint_widths, strict=True)
        ]
        encoded = np.concatenate(parts, axis=1)
        out = np.tile(self.base, (len(encoded), 1))
        out[:, self.dst] = encoded[:, self.src]
        return out


class Stencil:
    """Serialises runs of messages made by ``make()`` and filled by ``setter(msg)(row)``, where
    ``row`` holds one value per entry of ``kinds`` (``"double"``, ``"float"``, ``"varint"``).

    ``set_row`` must set every number from ``row`` and nothing else that varies; a value may be
    used in several places (one timestamp for every transform of a message). Runs of fewer than
    ``min_rows`` messages go through the library one by one.

    Example:
        >>> from foxglove_schemas_protobuf.Vector3_pb2 import Vector3
        >>> def setter(msg):
        ...     def set_row(row):
        ...         msg.x, msg.y, msg.z = row
        ...     return set_row
        >>> stencil = Stencil(Vector3, setter, ["double"] * 3, min_rows=0)
        >>> x, y, z = np.array([1.0, 0.0]), np.array([2.0, 5.0]), np.array([3.0, 6.0])
        >>> rows = stencil.encode([x, y, z])
        >>> [Vector3.FromString(b).x for b in rows]
        [1.0, 0.0]
        >>> rows[0] == Vector3(x=1, y=2, z=3).SerializeToString()
        True
    """

    def __init__(
        self,
        make: Callable[[], Message],
        setter: Setter,
        kinds: Sequence[str],
        min_rows: int = MIN_ROWS,
    ) -> None:
        unknown = set(kinds) - set(WIDTHS)
        if unknown:
            raise ValueError(f"unknown kinds {sorted(unknown)}: use {sorted(WIDTHS)}")
        self._make = make
        self._setter = setter
        self.kinds = tuple(kinds)
        self.min_rows = min_rows
        self._varints = [i for i, k in enumerate(self.kinds) if k == "varint"]
        self._templates: dict[tuple[int, ...], _Template] = {}

    def _one_by_one(self, columns: Sequence[np.ndarray]) -> list[bytes]:
        msg = self._make()
        out = []
        set_row = self._setter(msg)
        for row in zip(*(np.asarray(c).tolist() for c in columns), strict=True):
            set_row(row)  # every number is set: one message serves every row
            out.append(msg.SerializeToString())
        return out

    def _serialise(self, row: list) -> bytes:
        msg = self._make()
        self._setter(msg)(row)
        return msg.SerializeToString()

    def _template(self, key: tuple[int, ...]) -> _Template:
        if key not in self._templates:
            lengths = dict(zip(self._varints, key, strict=True))
            self._templates[key] = _Template(self._serialise, self.kinds, lengths)
        return self._templates[key]

    def encode(self, columns: Sequence[np.ndarray]) -> list[bytes]:
        """One (N,) array per entry of ``kinds`` -> the N messages' bytes, in order."""
        if len(columns) != len(self.kinds):
            raise ValueError(f"{len(columns)} columns for {len(self.kinds)} numbers")
        n = len(columns[0])
        if any(len(c) != n for c in columns):
            raise ValueError(f"columns of {sorted({len(c) for c in columns})} rows: one length")
        for i in self._varints:  # refused alike on both paths
            if not np.issubdtype(np.asarray(columns[i]).dtype, np.integer):
                raise ValueError(f"number {i} is a varint: give integers")
        # (V, N) each varint's encoded lengths (which refuses values < 0)
        lengths = np.stack([varint_length(columns[i]) for i in self._varints] or [np.zeros(n, int)])
        if n < self.min_rows or not n or not fast_writer():  # the library, message by message
            return self._one_by_one(columns)
        blocks = {
            kind: np.stack([columns[i] for i, k in enumerate(self.kinds) if k == kind], axis=1)
            if kind in self.kinds
            else np.zeros((n, 0))
            for kind in WIDTHS
        }
        if len(lengths) <= _CODED_VARINTS:  # one code per row: its varints' lengths, 4 bits each
            codes = (lengths << (4 * np.arange(len(lengths)))[:, None]).sum(axis=0)
            if codes.min() == codes.max():  # one group: no grouping to do
                keys = lengths[:, :1].T
                group = np.zeros(n, np.intp)
            else:
                _, first, group = np.unique(codes, return_index=True, return_inverse=True)
                keys = lengths[:, first].T
        else:
            keys, group = np.unique(lengths.T, axis=0, return_inverse=True)
        group = group.reshape(-1)
        out: list[bytes] = [b""] * n
        for g, key in enumerate(keys.tolist()):
            template = self._template(tuple(key) if self._varints else ())
            rows = np.flatnonzero(group == g) if len(keys) > 1 else None
            part = blocks if rows is None else {k: b[rows] for k, b in blocks.items()}
            blob = template.encode(part).tobytes()
            size = template.size
            for j, r in enumerate(range(n) if rows is None else rows.tolist()):
                out[r] = blob[j * size : (j + 1) * size]
        return out
