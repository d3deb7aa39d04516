"""Records <-> protobuf messages: both directions round-trip exactly (no simulator)."""

import json

import numpy as np

from cfdata.format import codec
from cfdata.format.interventions import Intervention, InterventionEvent, Scope, Space, Target
from cfdata.format.records import Episode, Role, TripletLink


def episode(n: int = 3, index: int = 4) -> Episode:
    rng = np.random.default_rng(index)
    iv = Intervention(Target.GOAL_POSE, (0.05, 1.0, 0.0325, 0.5), space=Space.A)
    step = Intervention(Target.BLOCK_MASS, (0.2,), scope=Scope.STEP, step=2, space=Space.B)
    return Episode(
        episode=index,
        role=Role.COUNTERFACTUAL,
        seed=2**62 + 5,
        task="pushing",
        actor="random",
        observations=rng.normal(size=(n + 1, 56)).astype(np.float32),
        actions=rng.uniform(-1, 1, (n, 9)).astype(np.float32),
        rewards=rng.normal(size=n),
        fractional_success=rng.uniform(size=n),
        times=np.arange(n + 1) * 0.012,
        triplet=2,
        confounders={"block_mass": (0.03,), "floor_friction": (0.5,)},
        world_params={"skip_frame": 3},
        task_params={"dense_reward_weights": [750.0, 250.0, 0.0]},
        initial_state={"tool_block": {"mass": 0.03}},
        interventions=(
            InterventionEvent(iv, (0.0, 0.0, 0.0325, 0.0), iv.value, True, 0, None),
            InterventionEvent(step, (0.03,), (0.03,), False, 2, (0.5,) * 56),
        ),
    )


def link() -> TripletLink:
    return TripletLink(2, 9, 3, 0, 4, 4, 0, 3, "goal_pose", {"block_mass": (0.03,)}, 1)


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
