"""Recordings that claim more bytes than they hold: one length set to 2**40 (or a u32 length to
2**32 - 1) at each place an MCAP file keeps one, finished and torn."""

from __future__ import annotations

import struct
from pathlib import Path

from mcap.reader import make_reader

HUGE = 2**40
#: the opcodes of the records walked here
_ATTACHMENT_INDEX, _METADATA, _FOOTER = 0x0A, 0x0C, 0x02


def _u64(data: bytearray, pos: int, value: int = HUGE) -> None:
    struct.pack_into("<Q", data, pos, value)


def _string_end(data: bytes, pos: int) -> int:
    """The byte after a u32-prefixed string at ``pos``."""
    (n,) = struct.unpack_from("<I", data, pos)
    return pos + 4 + n


def _summary_records(data: bytes) -> list[tuple[int, int]]:
    """(opcode, position) of every record of the summary section."""
    footer = len(data) - 8 - (1 + 8 + 8 + 8 + 4)
    (start,) = struct.unpack_from("<Q", data, footer + 9)
    out, pos = [], start
    while pos < footer:
        out.append((data[pos], pos))
        (length,) = struct.unpack_from("<Q", data, pos + 1)
        pos += 9 + length
    return out


def claims(src: Path) -> dict[str, bytes]:
    """Each variant of ``src`` (a finished recording) with one length claimed beyond the file."""
    data = src.read_bytes()
    with open(src, "rb") as f:
        summary = make_reader(f).get_summary()
    chunk = summary.chunk_indexes[len(summary.chunk_indexes) // 2]
    attachment = summary.attachment_indexes[len(summary.attachment_indexes) // 2]
    metadata = summary.metadata_indexes[0]
    index_records = [p for op, p in _summary_records(data) if op == _ATTACHMENT_INDEX]
    message_index = next(iter(chunk.message_index_offsets.values()))
    places: dict[str, tuple[int, int]] = {
        "attachment index length": (index_records[len(index_records) // 2] + 9 + 8, HUGE),
        "attachment record length": (attachment.offset + 1, HUGE),
        "chunk record length": (chunk.chunk_start_offset + 1, HUGE),
        "chunk uncompressed size": (chunk.chunk_start_offset + 9 + 16, HUGE),
        "message index record length": (message_index + 1, HUGE),
    }
    # fields behind strings: the attachment's data length, the chunk's data length
    pos = _string_end(data, _string_end(data, attachment.offset + 9 + 16))
    places["attachment data length"] = (pos, HUGE)
    pos = _string_end(data, chunk.chunk_start_offset + 9 + 28)
    places["chunk data length"] = (pos, HUGE)
    out = {}
    for name, (pos, value) in places.items():
        crafted = bytearray(data)
        _u64(crafted, pos, value)
        out[f"claims 2**40: {name}"] = bytes(crafted)
    # the header's metadata map: a u32 byte length after the name
    crafted = bytearray(data)
    struct.pack_into("<I", crafted, _string_end(data, metadata.offset + 9), 2**32 - 1)
    out["claims 2**32: metadata map length"] = bytes(crafted)
    # torn (no summary: read by the linear scan), a chunk or an attachment claiming 2**40
    cut = summary.attachment_indexes[-1].offset
    for name in ("chunk record length", "attachment record length", "attachment data length"):
        out[f"torn, claims 2**40: {name}"] = out[f"claims 2**40: {name}"][:cut]
    return out
