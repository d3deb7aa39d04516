"""Latching below CausalWorld's feasibility check gives the recordings CausalWorld's own
``set_starting_state`` gives, message for message (``benchmarks/verify_latching.py`` runs the
same comparison on 200 seeds per mode)."""

import pytest
from mcap.reader import make_reader

from cfdata.data.interventions import Target
from cfdata.recording.config import Factual, RecordConfig, parse_confounders
from cfdata.recording.recorder import record
from cfdata.sim.env import CausalWorldEnv

MODES = {
    "counterfactual-sampled": {"mode": "counterfactual", "factual": Factual.SAMPLED},
    "counterfactual-sampled-all": {"mode": "counterfactual", "factual": Factual.SAMPLED_ALL},
    "counterfactual-canonical": {"mode": "counterfactual", "factual": Factual.CANONICAL},
    "paper": {"mode": "paper"},
    "plain": {
        "mode": "plain",
        "confounders": parse_confounders("block_mass,floor_friction"),
        "intervene": Target.GOAL_POSE,
        "episode_steps": 20,
    },
    "stacking2-plain": {"mode": "plain", "task": "stacking2", "episode_steps": 20},
}


def _messages(path):
    with open(path, "rb") as f:
        return [(c.topic, m.log_time, m.data) for _, c, m in make_reader(f).iter_messages()]


@pytest.mark.parametrize("mode", list(MODES))
def test_unchecked_latching_records_what_set_starting_state_records(mode, tmp_path, monkeypatch):
    cfg = RecordConfig(count=4, horizon=8, seed=11, start_time=1.8e9, **MODES[mode]).validate()
    got = {}
    for unchecked in (True, False):
        monkeypatch.setattr(CausalWorldEnv, "unchecked", unchecked)
        out = tmp_path / f"{unchecked}.mcap"
        (path,) = record(RecordConfig(**{**cfg.__dict__, "out": out}))
        got[unchecked] = _messages(path)
    assert got[True] == got[False]
    assert len(got[True]) > 100


def test_canonical_triplets_latch_without_a_single_feasibility_check(tmp_path, monkeypatch):
    """Mass, friction and goals only: nothing goes through CausalWorld's checked call."""
    from cfdata.sim.world import causal_world

    cls = causal_world().envs.CausalWorld
    calls = []
    original = cls.set_starting_state

    def counted(self, *args, **kwargs):
        calls.append(args)
        return original(self, *args, **kwargs)

    monkeypatch.setattr(cls, "set_starting_state", counted)
    cfg = RecordConfig(
        count=3, horizon=8, seed=1, factual=Factual.CANONICAL, out=tmp_path / "c.mcap"
    )
    record(cfg.validate())
    assert calls == []
    monkeypatch.setattr(CausalWorldEnv, "unchecked", False)
    record(RecordConfig(**{**cfg.__dict__, "out": tmp_path / "d.mcap"}).validate())
    assert len(calls) >= 3 * 3  # the reference path: at least three checked latches a triplet


@pytest.mark.parametrize("factual", [Factual.SAMPLED, Factual.SAMPLED_ALL])
def test_stacking2_latched_unchecked_steps_as_set_starting_state_does(
    factual, tmp_path, monkeypatch
):
    """Each block's mass below the check, stacking2's goal tower (a task-level variable) through
    CausalWorld's checked call in both: the same observations, actions and rewards bit for bit;
    the recorded simulator states and intervention values agree to 1e-12 (the tower's stored
    quaternion takes one more save and restore, before the masses, on the checked path: its last
    digit can differ)."""
    import numpy as np

    from cfdata.format.reader import open_recording

    cfg = RecordConfig(
        task="stacking2", count=3, horizon=8, seed=11, start_time=1.8e9, factual=factual
    ).validate()
    got = {}
    for unchecked in (True, False):
        monkeypatch.setattr(CausalWorldEnv, "unchecked", unchecked)
        (path,) = record(RecordConfig(**{**cfg.__dict__, "out": tmp_path / f"{unchecked}.mcap"}))
        got[unchecked] = list(open_recording(path).episodes())
    for a, b in zip(got[True], got[False], strict=True):
        for field in ("observations", "actions", "rewards"):
            np.testing.assert_array_equal(getattr(a, field), getattr(b, field))
        assert a.confounders == b.confounders
        for x, y in zip(a.interventions, b.interventions, strict=True):
            assert x.intervention == y.intervention and x.accepted == y.accepted
            np.testing.assert_allclose(x.value_after, y.value_after, rtol=0, atol=1e-12)
