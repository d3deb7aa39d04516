"""Checksums of a recording: every MCAP CRC is checked before its bytes are trusted.

MCAP protects each chunk (``uncompressed_crc``), each attachment (``crc``), the whole data
section (``DataEnd.data_section_crc``) and the summary section (``Footer.summary_crc``). The
``mcap`` library checks only some of them, and only when asked; :func:`check_file` checks them
all, so a single flipped byte anywhere in a finished recording is found.
"""

from __future__ import annotations

import struct
import zlib
from pathlib import Path

from mcap.records import DataEnd

from cfdata.format.bounded import open_bounded, records

_MAGIC = b"\x89MCAP0\r\n"
_FOOTER = 1 + 8 + 8 + 8 + 4  # opcode, record length, summary_start, summary_offset_start, crc


def attachment_ok(raw: bytes) -> bool:
    """Whether an attachment record (opcode and length included) matches its own CRC (0: no
    CRC was written)."""
    crc = int.from_bytes(raw[-4:], "little")
    return crc == 0 or zlib.crc32(raw[9:-4]) == crc


def _summary_problems(data: bytes) -> list[str]:
    if len(data) < len(_MAGIC) * 2 + _FOOTER or data[-len(_MAGIC) :] != _MAGIC:
        return ["no footer (the file is not finished)"]
    footer = data[-len(_MAGIC) - _FOOTER : -len(_MAGIC)]
    summary_start, _, crc = struct.unpack("<QQI", footer[9:])
    if summary_start == 0 or crc == 0:
        return []
    if summary_start >= len(data):
        return ["the footer points past the end of the file"]
    body = data[summary_start : len(data) - len(_MAGIC) - 4]
    return [] if zlib.crc32(body) == crc else ["summary section CRC mismatch"]


def check_file(path: Path) -> list[str]:
    """Every CRC of the recording at ``path``: a list of problems (empty: all match)."""
    data = Path(path).read_bytes()
    problems: list[str] = []
    offsets = _attachment_offsets(data)
    for offset, length in offsets:
        if not attachment_ok(data[offset : offset + length]):
            problems.append(f"attachment at byte {offset}: CRC mismatch")
    try:
        with open_bounded(path) as f:
            for record in records(f, validate_crcs=True):
                if isinstance(record, DataEnd):
                    break
    except Exception as exc:  # CRC errors, and whatever a flipped byte breaks in parsing
        problems.append(f"data section: {type(exc).__name__}: {str(exc)[:120]}")
    return problems + _summary_problems(data)


def _attachment_offsets(data: bytes) -> list[tuple[int, int]]:
    """(offset, length) of every top-level attachment record, by walking the records."""
    out = []
    pos = len(_MAGIC)
    while pos + 9 <= len(data):
        opcode = data[pos]
        (length,) = struct.unpack_from("<Q", data, pos + 1)
        end = pos + 9 + length
        if end > len(data):
            break
        if opcode == 0x09:  # Attachment
            out.append((pos, 9 + length))
        if opcode == 0x0F:  # DataEnd: the summary follows
            break
        pos = end
    return out


__all__ = ["attachment_ok", "check_file"]
