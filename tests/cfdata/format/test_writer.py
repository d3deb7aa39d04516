"""The writer on its own: partial name until finished, every episode flushed, reader agrees."""

import numpy as np

from cfdata.data.layout import LAYOUT
from cfdata.format.denormalise import Denormaliser
from cfdata.format.header import RecordingHeader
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


def test_every_step_message_holds_its_steps_values(tmp_path):
    """/cfdata/step as a generic reader decodes it, for episode 0, an episode without steps, a
    short one and a long one: index, time, observation, the action that led there, reward,
    success."""
    from mcap.reader import make_reader
    from mcap_protobuf.decoder import DecoderFactory

    from cfdata.format import schema

    eps = [episode(n=0, index=0), episode(n=4, index=1), episode(n=200, index=2)]
    eps[1].rewards[1] = eps[2].rewards[7] = 0.0  # a number proto3 leaves out
    path = tmp_path / "w.mcap"
    with RecordingWriter(path, header(), denormaliser()) as w:
        for ep in eps:
            w.write_episode(ep)
    with open(path, "rb") as f:
        reader = make_reader(f, decoder_factories=[DecoderFactory()])
        steps = [m for *_, m in reader.iter_decoded_messages(topics=[schema.TOPIC_STEP])]
    assert [(s.episode, s.index) for s in steps] == [
        (e.episode, i) for e in eps for i in range(len(e) + 1)
    ]
    for s in steps:
        ep = eps[s.episode]
        assert s.time == ep.times[s.index]
        assert np.array_equal(np.float32(s.observation), ep.observations[s.index])
        if s.index == 0:
            assert (len(s.action), s.reward, s.fractional_success) == (0, 0.0, 0.0)
        else:
            assert np.array_equal(np.float32(s.action), ep.actions[s.index - 1])
            assert s.reward == ep.rewards[s.index - 1]
            assert s.fractional_success == ep.fractional_success[s.index - 1]
