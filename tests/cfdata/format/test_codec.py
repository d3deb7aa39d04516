"""Records <-> protobuf messages: both directions round-trip exactly (no simulator)."""

import json

import numpy as np

from cfdata.format import codec
from tests.helpers import episode, link


def test_an_episode_block_round_trips():
    ep = episode()
    got, links = codec.episode_from_block(codec.episode_to_block(ep, [link()]))
    assert links == [link()] and links[0].intervention_event == 1
    for name in ("observations", "actions", "rewards", "fractional_success", "times"):
        np.testing.assert_array_equal(getattr(got, name), getattr(ep, name))
        assert getattr(got, name).dtype == getattr(ep, name).dtype
    assert got.interventions == ep.interventions
    assert (got.role, got.seed, got.confounders, got.initial_state) == (
        ep.role,
        ep.seed,
        ep.confounders,
        ep.initial_state,
    )


def test_an_event_message_keeps_its_produced_observation_only_when_it_has_one():
    first, second = episode().interventions
    assert codec.event_from_proto(codec.event_to_proto(first, 4, 2)).observation is None
    assert codec.event_from_proto(codec.event_to_proto(second, 4, 2)) == second


def test_to_json_writes_numpy_values_with_sorted_keys():
    text = codec.to_json({"b": np.float32(0.5), "a": np.arange(2), "c": np.int64(3)})
    assert text == '{"a": [0, 1], "b": 0.5, "c": 3}' and json.loads(text)["c"] == 3
