"""The writer on its own: partial name until finished, every episode flushed, reader agrees."""

import numpy as np

from cfdata.format.denormalise import Denormaliser
from cfdata.format.header import RecordingHeader
from cfdata.format.layout import LAYOUT
from cfdata.format.reader import open_recording
from cfdata.format.writer import RecordingWriter
from tests.helpers import episode, link


def header() -> RecordingHeader:
    d = LAYOUT.dim
    return RecordingHeader(
        task="pushing",
        mode="counterfactual",
        config={},
        dt=0.012,
        spaces={},
        observation_layout=LAYOUT.to_json(),
        observation_low=(-1.0,) * d,
        observation_high=(1.0,) * d,
        observation_normalised=(True,) * d,
    )


def denormaliser() -> Denormaliser:
    return Denormaliser.from_header(header())


def test_written_episodes_and_links_read_back(tmp_path):
    path = tmp_path / "w.mcap"
    with RecordingWriter(path, header(), denormaliser()) as w:
        w.write_episode(episode(index=3))
        w.write_episode(episode(index=4), [link()])
        assert w.partial.exists() and not path.exists()
        assert w.counts == {"episodes": 2, "triplets": 1, "steps": 6, "interventions": 4}
    rec = open_recording(path)
    assert rec.complete and [e.episode for e in rec.episodes()] == [3, 4]
    assert rec.triplet_links() == [link()]
    (t,) = rec.triplets()
    assert t.intervention == episode().interventions[1]  # the event the link names


def test_close_incomplete_keeps_the_partial_name(tmp_path):
    w = RecordingWriter(tmp_path / "w.mcap", header(), denormaliser())
    w.write_episode(episode())
    assert w.close(complete=False) == tmp_path / "w.mcap.partial"
    rec = open_recording(tmp_path / "w.mcap.partial")
    assert not rec.complete and len(list(rec.episodes())) == 1


def test_the_denormaliser_maps_normalised_values_onto_the_bounds():
    low, high = np.array([0.0, -2.0]), np.array([4.0, 2.0])
    denorm = Denormaliser(low, high, np.array([True, False]))
    out = denorm(np.array([[-1.0, 0.5], [1.0, 0.5]], np.float32))
    np.testing.assert_allclose(out, [[0.0, 0.5], [4.0, 0.5]])
