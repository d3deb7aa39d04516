"""Reading MCAP records whose lengths are checked against the bytes the file holds.

Every length in an MCAP file (a record's, an attachment's data, a chunk's compressed and
uncompressed size, a string's) is a number the file claims. Read through ``mcap`` directly, a
claim of 2**40 bytes becomes an allocation of 2**40 bytes (Python's file reads allocate what they
are asked for before reading). Here every read goes through :class:`BoundedReader`, which refuses
to read past the end of the file, and a chunk is decompressed by :func:`chunk_data` in pieces, no
further than its claimed size, which may not exceed :data:`MAX_CHUNK_BYTES`. A claim beyond the
file is a :class:`~cfdata.base.errors.CorruptRecordingError` before anything is allocated.

``mcap``'s own record parsers do the rest (``Chunk.read``, ``breakup_chunk``, the summary).
"""

from __future__ import annotations

import io
from collections.abc import Iterable, Iterator
from dataclasses import replace
from pathlib import Path
from typing import BinaryIO

import zstandard
from mcap.data_stream import ReadDataStream
from mcap.records import Chunk, ChunkIndex, Message
from mcap.stream_reader import StreamReader, breakup_chunk

from cfdata.base.errors import CorruptRecordingError

#: The largest uncompressed chunk read (the writer's chunks are 1 MiB; mcap's default is 1 MiB
#: too). A chunk claiming more is refused as corrupt.
MAX_CHUNK_BYTES = 256 << 20
#: Decompressed output is produced this many bytes at a time.
_PIECE = 1 << 20


class BoundedReader:
    """A binary file whose reads never ask for more bytes than the file holds.

    ``read(n)`` with ``n`` beyond the end raises :class:`CorruptRecordingError` without
    allocating; seeking, telling and closing are the file's own. Hand it to ``mcap``'s readers
    wherever they would take the file.

    Example:
        >>> from cfdata.base.errors import CorruptRecordingError
        >>> from cfdata.format.bounded import BoundedReader
        >>> import io
        >>> r = BoundedReader(io.BytesIO(b"0123456789"), "x.mcap")
        >>> r.read(4), r.size
        (b'0123', 10)
        >>> try:
        ...     r.read(2**40)
        ... except CorruptRecordingError as exc:
        ...     print(exc)
        x.mcap: a record at byte 4 claims 1099511627776 bytes; the file holds 6 more
    """

    def __init__(self, f: BinaryIO, name: str | Path) -> None:
        self._f = f
        self.name = str(name)
        here = f.tell()
        self.size = f.seek(0, io.SEEK_END)
        f.seek(here)

    def read(self, n: int | None = -1) -> bytes:
        pos = self._f.tell()
        left = max(self.size - pos, 0)
        if n is None or n < 0:
            n = left
        elif n > left:
            raise CorruptRecordingError(
                f"{self.name}: a record at byte {pos} claims {n} bytes; the file holds {left} more"
            )
        return self._f.read(n)

    def seek(self, offset: int, whence: int = io.SEEK_SET) -> int:
        return self._f.seek(offset, whence)

    def tell(self) -> int:
        return self._f.tell()

    def seekable(self) -> bool:
        return True

    def readable(self) -> bool:
        return True

    def close(self) -> None:
        self._f.close()

    def __enter__(self) -> BoundedReader:
        return self

    def __exit__(self, *exc) -> None:
        self.close()


def open_bounded(path: str | Path) -> BoundedReader:
    """``path`` opened for reading through a :class:`BoundedReader`."""
    return BoundedReader(open(path, "rb"), path)  # noqa: SIM115 - the reader owns the file


def chunk_data(chunk: Chunk, name: str = "recording") -> bytes:
    """A chunk's records, decompressed no further than its claimed uncompressed size.

    Raises :class:`CorruptRecordingError` when the claim is over :data:`MAX_CHUNK_BYTES`, when
    the data decompresses to another size, or when the compression is unknown."""
    size = chunk.uncompressed_size
    if size > MAX_CHUNK_BYTES:
        raise CorruptRecordingError(
            f"{name}: a chunk claims {size} uncompressed bytes (at most {MAX_CHUNK_BYTES} read)"
        )
    if chunk.compression == "":
        data = chunk.data
    elif chunk.compression == "zstd":
        data = _inflate_zstd(chunk.data, size, name)
    else:
        raise CorruptRecordingError(f"{name}: chunk compression {chunk.compression!r} not read")
    if len(data) != size:
        raise CorruptRecordingError(
            f"{name}: a chunk holds {len(data)} bytes where it claims {size}"
        )
    return data


def _inflate_zstd(data: bytes, size: int, name: str) -> bytes:
    out = bytearray()
    try:
        with zstandard.ZstdDecompressor().stream_reader(data, read_across_frames=True) as r:
            while len(out) <= size and (piece := r.read(min(_PIECE, size + 1 - len(out)))):
                out += piece
    except zstandard.ZstdError as exc:
        raise CorruptRecordingError(f"{name}: a chunk does not decompress ({exc})") from None
    return bytes(out)


def chunk_records(chunk: Chunk, validate_crc: bool = False, name: str = "recording") -> list:
    """The Schema, Channel and Message records inside ``chunk`` (``mcap``'s own parser, given
    the bounded decompression of :func:`chunk_data`)."""
    plain = replace(chunk, compression="", data=chunk_data(chunk, name))
    return breakup_chunk(plain, validate_crc=validate_crc)


def records(f: BoundedReader, validate_crcs: bool = False, chunks: bool = True) -> Iterator:
    """Every record of the file in order from the start, a chunk's records in place of the
    chunk (``mcap``'s StreamReader over the bounded file; chunks through :func:`chunk_records`;
    ``chunks=False`` skips what chunks hold, read but not decompressed)."""
    reader = StreamReader(
        f, skip_magic=False, emit_chunks=True, validate_crcs=validate_crcs, record_size_limit=f.size
    )
    for record in reader.records:
        if isinstance(record, Chunk):
            if chunks:
                yield from chunk_records(record, validate_crcs, f.name)
        else:
            yield record


def indexed_messages(
    f: BoundedReader, chunk_indexes: Iterable[ChunkIndex], channel_ids: set[int]
) -> Iterator[Message]:
    """The messages of ``channel_ids``, chunk by chunk in file order, read through the
    summary's chunk indexes (only the chunks that hold one of those channels)."""
    for index in sorted(chunk_indexes, key=lambda c: c.chunk_start_offset):
        if channel_ids.isdisjoint(index.message_index_offsets):
            continue
        f.seek(index.chunk_start_offset + 1 + 8)
        chunk = Chunk.read(ReadDataStream(f))
        for record in chunk_records(chunk, name=f.name):
            if isinstance(record, Message) and record.channel_id in channel_ids:
                yield record


__all__ = [
    "MAX_CHUNK_BYTES",
    "BoundedReader",
    "chunk_data",
    "chunk_records",
    "indexed_messages",
    "open_bounded",
    "records",
]
