"""The typed recording header: read and written in one place, the same bytes both ways, older
schema-2 files still open."""

import numpy as np
import pytest

from cfdata.base.errors import CorruptRecordingError
from cfdata.format.denormalise import Denormaliser
from cfdata.format.header import RecordingHeader
from cfdata.format.reader import _scan, open_recording
from cfdata.format.recover import recover
from cfdata.format.schema import RECORDING_METADATA
from cfdata.format.writer import RecordingWriter
from cfdata.reports.card import card
from tests.helpers import RawHeader

#: The keys a schema-2 writer has always written; the rest came later.
OLDEST = (
    "schema_version",
    "task",
    "mode",
    "config",
    "observation_layout",
    "observation_low",
    "observation_high",
    "observation_normalised",
    "spaces",
    "dt",
)


def _metadata(path) -> dict[str, str]:
    return _scan(path).metadata[RECORDING_METADATA]


def test_a_recordings_header_reads_and_writes_back_to_the_same_strings_in_the_same_order(cf_file):
    raw = _metadata(cf_file)
    header = RecordingHeader.from_metadata(raw)
    assert list(header.to_metadata().items()) == list(raw.items())
    assert header == open_recording(cf_file).header
    assert header.dim == 56 and len(header.observation_low) == 56
    assert isinstance(header.dt, float) and isinstance(header.action_dim, int)
    assert header.extra == {}


def test_an_older_schema_2_file_without_the_later_keys_opens_and_recovers_without_them(
    cf_file, tmp_path
):
    rec = open_recording(cf_file)
    old = {k: v for k, v in rec.header.to_metadata().items() if k in OLDEST}
    old["written_by"] = "an older cfdata"  # a key this version does not know
    path = tmp_path / "old.mcap"
    with RecordingWriter(path, RawHeader(old), Denormaliser.from_header(rec.header)) as w:
        for ep in rec.episodes():
            w.write_episode(ep)
    again = open_recording(path)
    assert again.header.robot_urdf is None and again.header.observation_units is None
    assert again.header.extra == {"written_by": "an older cfdata"}
    text = card(again)  # falls back on the toolkit's constants
    assert "| `robot.joint_positions` |" in text and "shard 1 of 1" in text
    out = recover(path, tmp_path / "recovered.mcap").path
    written = _metadata(out)
    assert set(written) == {*OLDEST, "written_by", "recovered_from"}
    assert written["recovered_from"] == "old.mcap"
    np.testing.assert_array_equal(
        next(open_recording(out).episodes()).observations, next(rec.episodes()).observations
    )


@pytest.mark.parametrize(
    "change, message",
    [
        ({"dt": "fast"}, "header field 'dt' cannot be read"),
        ({"config": "[1, 2]"}, "header field 'config' cannot be read"),
        ({"observation_low": "[0.0]"}, "header field 'observation_low' is not 56 values"),
        ({"task": ""}, "header has no 'task'"),
    ],
)
def test_a_damaged_field_is_one_named_error(cf_file, change, message):
    raw = {**_metadata(cf_file), **change}
    with pytest.raises(CorruptRecordingError, match=message):
        RecordingHeader.from_metadata(raw, "x.mcap")
