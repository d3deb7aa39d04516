"""An MCAP writer that takes a run of messages of one channel at once.

``mcap.writer.Writer`` builds, indexes and counts each message in interpreted Python (a
``Message`` record, its index entry, the statistics: about half of a plain recording's writer
cost, three messages a simulator step). :class:`McapWriter` writes the same records: for the
same calls in the same order it produces the same bytes as ``mcap.writer.Writer`` with
chunking, zstd, every index, the summary, its offsets and the data section's CRC (tested byte for
byte, chunk splits included). :meth:`McapWriter.add_messages` builds a run's ``Message``
records in one pass and finds its chunk splits and index entries with numpy: the bytes
``add_message`` one by one would write.

Records other than messages and message indexes are the library's own (``mcap.records``).
"""

from __future__ import annotations

import struct
import zlib
from collections.abc import Sequence
from typing import IO

import numpy as np
import zstandard
from mcap.data_stream import RecordBuilder
from mcap.opcode import Opcode
from mcap.records import (
    Attachment,
    AttachmentIndex,
    Channel,
    Chunk,
    ChunkIndex,
    DataEnd,
    Footer,
    Header,
    McapRecord,
    Metadata,
    MetadataIndex,
    Schema,
    Statistics,
    SummaryOffset,
)
from mcap.writer import LIBRARY_IDENTIFIER, MCAP0_MAGIC, CompressionType, Writer

#: A Message record's fixed part: opcode, record length, channel, sequence, log and publish time
_HEAD = struct.Struct("<BQHIQQ")


def _record(record: McapRecord) -> bytes:
    builder = RecordBuilder()
    record.write(builder)
    return builder.end()


def message_records(
    channel_id: int,
    log_times: np.ndarray,
    publish_times: np.ndarray,
    sequences: np.ndarray,
    data: Sequence[bytes],
) -> tuple[bytes, np.ndarray]:
    """N messages of one channel -> (their Message records end to end, (N,) where each starts)."""
    pack = _HEAD.pack
    op = int(Opcode.MESSAGE)
    fixed = _HEAD.size - 9  # a record's length leaves out its opcode and the length itself
    rows = zip(data, sequences.tolist(), log_times.tolist(), publish_times.tolist(), strict=True)
    records = b"".join(
        [
            x
            for d, seq, log, pub in rows
            for x in (pack(op, len(d) + fixed, channel_id, seq, log, pub), d)
        ]
    )
    sizes = np.fromiter(map(len, data), np.int64, len(data)) + _HEAD.size
    return records, np.cumsum(sizes) - sizes


class McapWriter:
    """Writes an indexed, chunked MCAP file to ``stream`` (positioned at its start).

    The calls of ``mcap.writer.Writer`` (``start``, ``register_schema``, ``register_channel``,
    ``add_message``, ``add_attachment``, ``add_metadata``, ``flush``, ``finish``) with its
    defaults and ``enable_data_crcs=True``; ``compression`` is ``"zstd"`` or ``""`` (none).
    A chunk is closed after the message (or the schema or channel record, if the chunk holds a
    message) that takes it past ``chunk_size`` bytes, or by ``flush``. Messages are ``bytes``;
    times are below 2**64. Unlike the library, a channel's metadata is copied when it is
    registered, and ``stream`` is written to as given (no ``BufferedWriter`` around a raw one).

    Example:
        >>> import io
        >>> out = io.BytesIO()
        >>> w = McapWriter(out)
        >>> w.start(profile="", library="demo")
        >>> ch = w.register_channel("/n", "json", w.register_schema("n", "jsonschema", b"{}"))
        >>> w.add_messages(ch, [10, 20], [b'{"n": 1}', b'{"n": 2}'])
        >>> w.finish()
        >>> from mcap.reader import make_reader
        >>> [m.data for _, _, m in make_reader(io.BytesIO(out.getvalue())).iter_messages()]
        [b'{"n": 1}', b'{"n": 2}']
    """

    def __init__(
        self, stream: IO[bytes], chunk_size: int = 1 << 20, compression: str = "zstd"
    ) -> None:
        if compression not in ("zstd", ""):
            raise ValueError(f"compression {compression!r}: use 'zstd' or ''")
        self._stream = stream
        self._chunk_size = chunk_size
        self._compression = compression
        self._crc = 0  # of the data section, as it is written
        self._schemas: list[Schema] = []
        self._channels: list[Channel] = []
        self._stats = Statistics(
            attachment_count=0,
            channel_count=0,
            channel_message_counts={},
            chunk_count=0,
            message_count=0,
            message_start_time=0,
            message_end_time=0,
            metadata_count=0,
            schema_count=0,
        )
        self._chunk_indexes: list[ChunkIndex] = []
        self._attachment_indexes: list[AttachmentIndex] = []
        self._metadata_indexes: list[MetadataIndex] = []
        self._reset_chunk()

    # -- the chunk in progress --------------------------------------------------------------

    def _reset_chunk(self) -> None:
        self._parts: list[bytes | memoryview] = []
        self._count = 0  # bytes in the chunk
        self._messages = 0
        self._start = self._end = 0
        #: per channel, in order of its first message in the chunk: (log time, offset) arrays
        self._index: dict[int, list[np.ndarray]] = {}

    def _append(self, data: bytes | memoryview) -> None:
        self._parts.append(data)
        self._count += len(data)

    def _emit(self, data: bytes) -> None:
        """Write to the data section (its CRC kept)."""
        self._crc = zlib.crc32(data, self._crc)
        self._stream.write(data)

    def _close_chunk(self) -> None:
        if not self._messages:
            return
        self._stats.chunk_count += 1
        data = b"".join(self._parts)
        packed = zstandard.compress(data) if self._compression else data
        chunk = Chunk(
            compression=self._compression,
            data=packed,
            message_start_time=self._start,
            message_end_time=self._end,
            uncompressed_crc=zlib.crc32(data),
            uncompressed_size=len(data),
        )
        start = self._stream.tell()
        record = _record(chunk)
        self._emit(record)
        offsets = {}
        indexes = []
        at = start + len(record)
        for channel, entries in self._index.items():
            pairs = np.concatenate(entries).astype("<u8")
            head = struct.pack(
                "<BQHI", Opcode.MESSAGE_INDEX, 6 + pairs.nbytes, channel, pairs.nbytes
            )
            offsets[channel] = at + sum(map(len, indexes))
            indexes.append(head + pairs.tobytes())
        joined = b"".join(indexes)
        self._chunk_indexes.append(
            ChunkIndex(
                message_start_time=self._start,
                message_end_time=self._end,
                chunk_start_offset=start,
                chunk_length=len(record),
                message_index_offsets=offsets,
                message_index_length=len(joined),
                compression=self._compression,
                compressed_size=len(packed),
                uncompressed_size=len(data),
            )
        )
        self._emit(joined)
        self._reset_chunk()

    def _maybe_close_chunk(self) -> None:
        if self._count > self._chunk_size:
            self._close_chunk()

    def _count_messages(self, channel_id: int, n: int, low: int, high: int) -> None:
        """Statistics and chunk times for ``n`` messages (their least and greatest log time),
        as the library counts them one by one."""
        s = self._stats
        s.message_start_time = low if s.message_count == 0 else min(low, s.message_start_time)
        s.message_end_time = max(high, s.message_end_time)
        s.channel_message_counts[channel_id] = s.channel_message_counts.get(channel_id, 0) + n
        s.message_count += n
        self._start = low if self._messages == 0 else min(low, self._start)
        self._end = max(high, self._end)
        self._messages += n

    # -- the library's calls ----------------------------------------------------------------

    def start(self, profile: str = "", library: str = LIBRARY_IDENTIFIER) -> None:
        self._emit(MCAP0_MAGIC)
        self._emit(_record(Header(profile, library)))

    def register_schema(self, name: str, encoding: str, data: bytes) -> int:
        schema = Schema(id=len(self._schemas) + 1, data=data, encoding=encoding, name=name)
        self._schemas.append(schema)
        self._stats.schema_count += 1
        self._append(_record(schema))
        self._maybe_close_chunk()
        return schema.id

    def register_channel(
        self, topic: str, message_encoding: str, schema_id: int, metadata: dict | None = None
    ) -> int:
        channel = Channel(
            id=len(self._channels) + 1,
            topic=topic,
            message_encoding=message_encoding,
            schema_id=schema_id,
            metadata=dict(metadata or {}),
        )
        self._channels.append(channel)
        self._stats.channel_count += 1
        self._append(_record(channel))
        self._maybe_close_chunk()
        return channel.id

    def add_message(
        self, channel_id: int, log_time: int, data: bytes, publish_time: int, sequence: int = 0
    ) -> None:
        head = _HEAD.pack(
            Opcode.MESSAGE, len(data) + _HEAD.size - 9, channel_id, sequence, log_time, publish_time
        )
        self._count_messages(channel_id, 1, log_time, log_time)
        entry = np.array([[log_time, self._count]], np.uint64)
        self._index.setdefault(channel_id, []).append(entry)
        self._append(head + data)
        self._maybe_close_chunk()

    def add_messages(
        self,
        channel_id: int,
        log_times: Sequence[int] | np.ndarray,
        data: Sequence[bytes],
        publish_times: Sequence[int] | np.ndarray | None = None,
        sequences: Sequence[int] | np.ndarray | None = None,
    ) -> None:
        """``add_message`` for each of N messages of one channel, in order, at once: (N,) log
        times, publish times (the log times by default), sequences (0 by default)."""
        n = len(data)
        if not n:
            return
        log = np.asarray(log_times, dtype=np.uint64)
        pub = log if publish_times is None else np.asarray(publish_times, dtype=np.uint64)
        seq = np.zeros(n, np.int64) if sequences is None else np.asarray(sequences, np.int64)
        if not len(log) == len(pub) == len(seq) == n:
            raise ValueError("one log time, publish time and sequence per message")
        records, starts = message_records(channel_id, log, pub, seq, data)
        view = memoryview(records)
        ends = np.append(starts[1:], len(records))
        lo = 0
        while lo < n:
            # the library closes the chunk after the first message that takes it past its size
            over = np.flatnonzero(self._count + ends[lo:] - starts[lo] > self._chunk_size)
            hi = n if not over.size else lo + int(over[0]) + 1
            part = log[lo:hi]
            self._count_messages(channel_id, hi - lo, int(part.min()), int(part.max()))
            offsets = (self._count + starts[lo:hi] - starts[lo]).astype(np.uint64)
            self._index.setdefault(channel_id, []).append(np.stack([part, offsets], axis=1))
            self._append(view[starts[lo] : ends[hi - 1]])
            self._maybe_close_chunk()
            lo = hi

    def add_attachment(
        self, create_time: int, log_time: int, name: str, media_type: str, data: bytes
    ) -> None:
        offset = self._stream.tell()
        self._stats.attachment_count += 1
        attachment = Attachment(
            create_time=create_time, log_time=log_time, name=name, media_type=media_type, data=data
        )
        record = _record(attachment)
        self._attachment_indexes.append(
            AttachmentIndex(
                offset=offset,
                length=len(record),
                create_time=create_time,
                log_time=log_time,
                data_size=len(data),
                name=name,
                media_type=media_type,
            )
        )
        self._emit(record)

    def add_metadata(self, name: str, data: dict[str, str]) -> None:
        offset = self._stream.tell()
        self._stats.metadata_count += 1
        record = _record(Metadata(name=name, metadata=data))
        self._metadata_indexes.append(MetadataIndex(offset=offset, length=len(record), name=name))
        self._emit(record)

    def flush(self) -> None:
        """Close the chunk in progress (if it holds a message) and flush the stream."""
        self._close_chunk()
        self._stream.flush()

    def finish(self) -> None:
        """The data section's end, the summary and the footer (the stream is left open)."""
        self._close_chunk()
        self._emit(_record(DataEnd(self._crc)))
        summary_start = self._stream.tell()
        builder = RecordBuilder()
        offsets = []
        groups = [
            (Opcode.SCHEMA, self._schemas),
            (Opcode.CHANNEL, self._channels),
            (Opcode.STATISTICS, [self._stats]),
            (Opcode.CHUNK_INDEX, self._chunk_indexes),
            (Opcode.ATTACHMENT_INDEX, self._attachment_indexes),
            (Opcode.METADATA_INDEX, self._metadata_indexes),
        ]
        for opcode, records in groups:
            group_start = builder.count
            for record in records:
                record.write(builder)
            offsets.append(
                SummaryOffset(
                    group_opcode=opcode,
                    group_start=summary_start + group_start,
                    group_length=builder.count - group_start,
                )
            )
        offset_start = summary_start + builder.count
        for offset in offsets:
            offset.write(builder)
        summary = builder.end()
        footer_head = struct.pack("<BQQQ", Opcode.FOOTER, 20, summary_start, offset_start)
        crc = zlib.crc32(footer_head, zlib.crc32(summary))
        self._stream.write(summary)
        footer = Footer(
            summary_start=summary_start, summary_offset_start=offset_start, summary_crc=crc
        )
        self._stream.write(_record(footer))
        self._stream.write(MCAP0_MAGIC)


class LibraryWriter(Writer):
    """mcap's own ``Writer`` with :class:`McapWriter`'s constructor and ``add_messages``: the
    reference the fast writer is checked against, and what recordings are written with when
    ``CFDATA_FAST_WRITER=0`` (:func:`cfdata.format.stencil.fast_writer`). The same calls give
    the same bytes (``tests/cfdata/format/test_mcap_writer.py``)."""

    def __init__(
        self, stream: IO[bytes], chunk_size: int = 1 << 20, compression: str = "zstd"
    ) -> None:
        kind = {"zstd": CompressionType.ZSTD, "": CompressionType.NONE}[compression]
        super().__init__(stream, chunk_size=chunk_size, compression=kind, enable_data_crcs=True)

    def add_messages(
        self,
        channel_id: int,
        log_times: Sequence[int],
        data: Sequence[bytes],
        publish_times: Sequence[int] | None = None,
        sequences: Sequence[int] | None = None,
    ) -> None:
        """:meth:`McapWriter.add_messages`, one ``add_message`` at a time."""
        for k, (t, d) in enumerate(zip(log_times, data, strict=True)):
            self.add_message(
                channel_id,
                log_time=int(t),
                data=d,
                publish_time=int(t if publish_times is None else publish_times[k]),
                sequence=0 if sequences is None else int(sequences[k]),
            )
