"""A single flipped byte anywhere in a finished recording is found before its bytes are used."""

import pytest
from typer.testing import CliRunner

from cfdata.base.errors import CorruptRecordingError
from cfdata.cli import app
from cfdata.format.integrity import check_file
from cfdata.format.reader import open_recording
from cfdata.recording.validate import validate


def _flipped(src, dst, position):
    data = bytearray(src.read_bytes())
    data[position] ^= 0x10
    dst.write_bytes(bytes(data))
    return dst


def test_a_clean_recording_passes_every_crc(cf_file):
    assert check_file(cf_file) == []
    assert validate(open_recording(cf_file)).ok


def test_every_flipped_byte_is_found(cf_file, tmp_path):
    size = cf_file.stat().st_size
    positions = sorted({*range(0, size, max(1, size // 150)), *range(size - 48, size)})
    for i in positions:
        bad = _flipped(cf_file, tmp_path / "bad.mcap", i)
        try:
            report = validate(open_recording(bad))
        except CorruptRecordingError:
            continue  # refused at open: as good as found
        assert not report.ok, f"byte {i} of {size} flipped and not found"


def test_a_damaged_episode_block_is_refused_by_the_reader(cf_file, tmp_path):
    rec = open_recording(cf_file)
    with open(cf_file, "rb") as f:
        from mcap.reader import make_reader

        index = make_reader(f).get_summary().attachment_indexes[2]
    bad = _flipped(cf_file, tmp_path / "block.mcap", index.offset + index.length // 2)
    with pytest.raises(CorruptRecordingError, match="CRC"):
        list(open_recording(bad).episodes())
    assert len(list(rec.episodes())) == 6


@pytest.mark.parametrize("position", [300, -20])
def test_validate_exits_non_zero_in_one_line_or_with_its_report(cf_file, tmp_path, position):
    size = cf_file.stat().st_size
    bad = _flipped(cf_file, tmp_path / "x.mcap", position % size)
    r = CliRunner().invoke(app, ["validate", str(bad)])
    assert r.exit_code in (1, 2) and "Traceback" not in r.output
