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
