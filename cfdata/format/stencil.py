"""Many messages of one protobuf type that differ only in their numbers, serialised at once.

The protobuf library serialises a template message, filled by the same function that fills a
message one at a time, with every number set to a sentinel; which bytes each number controls is
found by serialising it again with that number alone changed. A run of N messages is then the
template repeated, each number's bytes written by numpy for all N rows at once, where the library
would fill and serialise N messages one by one (the writer's per-step cost).

What the library writes is kept: field order, tags, lengths, strings. The one difference is that
a number equal to its default (0) is written where proto3 would leave it out; a reader decodes
the same message (tested against the library, and byte-identical to it when no number is 0).

A varint keeps its length only among values of the same encoded length, so rows are grouped by
the encoded lengths of their varints, one template per group (cached).
"""

from __future__ import annotations

from collections.abc import Callable, Sequence

import numpy as np
from google.protobuf.message import Message

#: The kinds of number a stencil writes: fixed-width little-endian floats, and varints
#: (non-negative integers: uint32, uint64, and int32 / int64 of values >= 0).
WIDTHS = {"double": 8, "float": 4, "varint": 0}
_DTYPES = {"double": "<f8", "float": "<f4"}

#: 2**7, 2**14, ..., 2**56: where a varint grows by a byte (int64 values reach 9 bytes)
_VARINT_STEPS = np.int64(1) << (7 * np.arange(1, 9, dtype=np.int64))

Fill = Callable[[Message, Sequence[float | int]], None]


def varint_length(values: np.ndarray) -> np.ndarray:
    """(N,) non-negative integers -> (N,) their varint lengths in bytes (1 for 0)."""
    v = np.asarray(values, dtype=np.int64)
    if v.size and v.min() < 0:
        raise ValueError("a stencil writes varints of values >= 0 only")
    return 1 + (v[..., None] >= _VARINT_STEPS).sum(axis=-1)


def varint_bytes(values: np.ndarray, length: int) -> np.ndarray:
    """(N,) non-negative integers, each of varint length ``length`` -> (N, length) uint8."""
    v = np.asarray(values, dtype=np.int64).astype(np.uint64)
    shifts = np.arange(length, dtype=np.uint64) * np.uint64(7)
    out = ((v[:, None] >> shifts) & np.uint64(0x7F)).astype(np.uint8)
    out[:, :-1] |= 0x80
    return out


def _sentinel(kind: str, length: int, which: int) -> float | int:
    """A value whose every encoded byte differs between ``which`` 0 and 1 (and none is 0)."""
    if kind == "varint":  # lower 7-bit groups 0x11 / 0x22, top group 1 / 2 (fits an int32)
        low = 0x11 * (which + 1)
        return sum(low << (7 * k) for k in range(length - 1)) + ((which + 1) << (7 * (length - 1)))
    return float(np.frombuffer(bytes([0x11 * (which + 1)]) * WIDTHS[kind], _DTYPES[kind])[0])


class _Template:
    """One group's template: its bytes and where each number's bytes lie in them."""

    def __init__(self, serialise: Callable[[list], bytes], kinds: Sequence[str], lengths: dict):
        self.widths = [WIDTHS[k] or lengths[i] for i, k in enumerate(kinds)]
        values = [_sentinel(k, w, 0) for k, w in zip(kinds, self.widths, strict=True)]
        base = np.frombuffer(serialise(values), np.uint8)
        self.base, self.size = base, len(base)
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
            self.starts.append(runs[:, 0])

    def encode(self, kinds: Sequence[str], columns: Sequence[np.ndarray]) -> np.ndarray:
        """(N,) per number -> (N, size) uint8, the N messages' bytes."""
        out = np.tile(self.base, (len(columns[0]), 1))
        for kind, width, starts, col in zip(kinds, self.widths, self.starts, columns, strict=True):
            if kind == "varint":
                data = varint_bytes(col, width)
            else:
                data = np.ascontiguousarray(col, dtype=_DTYPES[kind]).view(np.uint8)
                data = data.reshape(-1, width)
            for s in starts.tolist():
                out[:, s : s + width] = data
        return out


class Stencil:
    """Serialises runs of messages made by ``make()`` and filled by ``fill(msg, row)``, where
    ``row`` holds one value per entry of ``kinds`` (``"double"``, ``"float"``, ``"varint"``).

    ``fill`` must set every number from ``row`` and nothing else that varies; a value may be
    used in several places (one timestamp for every transform of a message).

    Example:
        >>> from foxglove_schemas_protobuf.Vector3_pb2 import Vector3
        >>> def fill(msg, row):
        ...     msg.x, msg.y, msg.z = row
        >>> stencil = Stencil(Vector3, fill, ["double"] * 3)
        >>> x, y, z = np.array([1.0, 0.0]), np.array([2.0, 5.0]), np.array([3.0, 6.0])
        >>> rows = stencil.encode([x, y, z])
        >>> [Vector3.FromString(b).x for b in rows]
        [1.0, 0.0]
        >>> rows[0] == Vector3(x=1, y=2, z=3).SerializeToString()
        True
    """

    def __init__(self, make: Callable[[], Message], fill: Fill, kinds: Sequence[str]) -> None:
        unknown = set(kinds) - set(WIDTHS)
        if unknown:
            raise ValueError(f"unknown kinds {sorted(unknown)}: use {sorted(WIDTHS)}")
        self._make, self._fill, self.kinds = make, fill, tuple(kinds)
        self._varints = [i for i, k in enumerate(self.kinds) if k == "varint"]
        self._templates: dict[tuple[int, ...], _Template] = {}

    def _serialise(self, row: list) -> bytes:
        msg = self._make()
        self._fill(msg, row)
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
        lengths = np.stack([varint_length(columns[i]) for i in self._varints] or [np.zeros(n, int)])
        keys, group = np.unique(lengths.T, axis=0, return_inverse=True)
        out: list[bytes] = [b""] * n
        for g, key in enumerate(keys):
            rows = np.flatnonzero(group.reshape(-1) == g)
            template = self._template(tuple(key.tolist()) if self._varints else ())
            blob = template.encode(self.kinds, [np.asarray(c)[rows] for c in columns]).tobytes()
            size = template.size
            for j, r in enumerate(rows.tolist()):
                out[r] = blob[j * size : (j + 1) * size]
        return out
