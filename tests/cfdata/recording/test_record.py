"""Recording modes on the real CausalWorld, read back through the reader."""

import numpy as np
import pytest

from cfdata.format.reader import open_recording
from cfdata.recording.config import RecordConfig
from cfdata.recording.items import ItemGenerator
from cfdata.recording.recorder import record
from cfdata.recording.validate import validate
from cfdata.sim.actors import load_actor
from cfdata.sim.env import CausalWorldEnv
from tests.helpers import TINY, make, messages


def test_written_equals_read(cf_file):
    cfg = RecordConfig(out=cf_file, **TINY)
    env = CausalWorldEnv(cfg.task, seed=cfg.seed)
    gen = ItemGenerator(cfg, env, load_actor(cfg.actor, cfg.task, cfg.seed))
    expected = [ep for i in range(cfg.count) for ep in gen.item(i).episodes]
    env.close()
    got = list(open_recording(cf_file).episodes())
    assert len(got) == len(expected) == 2 * cfg.count
    for a, b in zip(expected, got, strict=True):
        np.testing.assert_array_equal(a.observations, b.observations)
        np.testing.assert_array_equal(a.actions, b.actions)
        np.testing.assert_array_equal(a.rewards, b.rewards)
        np.testing.assert_array_equal(a.fractional_success, b.fractional_success)
        assert (a.role, a.seed, a.confounders, a.interventions) == (
            b.role,
            b.seed,
            b.confounders,
            b.interventions,
        )
        assert a.initial_state.keys() == b.initial_state.keys()


def test_same_seed_same_messages_other_seed_other_data(tmp_path):
    a = make(tmp_path, "a", count=2, start_time=1.8e9)
    b = make(tmp_path, "b", count=2, start_time=1.8e9)
    c = make(tmp_path, "c", count=2, seed=8)
    (ma, ba), (mb, bb) = messages(a), messages(b)
    assert len(ma) > 100 and ma == mb and ba == bb  # every message byte-identical
    ta, tc = next(open_recording(a).triplets()), next(open_recording(c).triplets())
    assert not np.array_equal(ta.ab, tc.ab)


@pytest.mark.slow
def test_result_does_not_depend_on_the_number_of_workers(tmp_path, cf_file):
    paths = record(RecordConfig(out=tmp_path / "w2.mcap", workers=2, **TINY))
    assert [p.name for p in paths] == ["w2-01of02.mcap", "w2-02of02.mcap"]
    two = [t for p in paths for t in open_recording(p).triplets()]
    one = list(open_recording(cf_file).triplets())
    assert [t.index for t in two] == [t.index for t in one]
    for a, b in zip(one, two, strict=True):
        np.testing.assert_array_equal(a.ab, b.ab)
        np.testing.assert_array_equal(a.d, b.d)
        assert a.confounders == b.confounders


@pytest.mark.parametrize("mode", ["counterfactual", "paper"])
def test_picking_records_and_resimulates(tmp_path, mode):
    path = make(tmp_path, f"pick-{mode}", task="picking", count=2, mode=mode)
    rec = open_recording(path)
    assert rec.task == "picking" and len(list(rec.triplets())) == 2
    report = validate(rec, resimulate=2)
    assert report.ok, report.problems
    assert report.max_deviation == 0.0


def test_validate_resimulates_exactly(cf_file, paper_file):
    for path in (cf_file, paper_file):
        report = validate(open_recording(path), resimulate=3)
        assert report.ok, report.problems
        assert report.resimulated == 3 and report.max_deviation == 0.0
