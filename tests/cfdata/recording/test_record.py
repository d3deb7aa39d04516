"""Recording modes on the real CausalWorld, read back through the reader."""

import numpy as np
import pytest

from cfdata.data.interventions import Target, current_value
from cfdata.data.layout import LAYOUT
from cfdata.format.reader import open_recording
from cfdata.recording.config import Factual, Mode, RecordConfig
from cfdata.recording.modes import ItemGenerator
from cfdata.recording.recorder import record
from cfdata.recording.validate import INTERVENED_VARIABLES, validate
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


def test_triplet_shapes_and_start_state_shared_except_intervened_dims(cf_file):
    triplets = list(open_recording(cf_file).triplets())
    assert len(triplets) == TINY["count"]
    T = TINY["horizon"]
    free = np.zeros(LAYOUT.dim, bool)
    for var in INTERVENED_VARIABLES[triplets[0].intervention.intervention.target]:
        free[LAYOUT.slice(var)] = True
    for t in triplets:
        assert t.ab.shape == (T, 56) and t.c.shape == (56,) and t.d.shape == (T - 1, 56)
        assert t.ab.dtype == t.c.dtype == t.d.dtype == np.float32
        np.testing.assert_array_equal(t.ab[0][~free], t.c[~free])
        assert np.abs(t.ab[0][free] - t.c[free]).max() > 1e-3  # the goal really moved


def test_confounders_differ_between_triplets_and_stay_fixed_within(cf_file):
    rec = open_recording(cf_file)
    triplets = list(rec.triplets())
    masses = {t.confounders["block_mass"] for t in triplets}
    frictions = {t.confounders["floor_friction"] for t in triplets}
    assert len(masses) == len(frictions) == len(triplets)
    for t in triplets:
        fact, cf = rec.episode(t.factual_episode), rec.episode(t.counterfactual_episode)
        assert fact.confounders == cf.confounders == t.confounders
        for ep in (fact, cf):
            latched = {
                e.intervention.target.value: e.value_after
                for e in ep.interventions
                if e.intervention.target.value in t.confounders
            }
            assert latched == t.confounders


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


def test_canonical_factual_starts_are_identical(tmp_path):
    rec = open_recording(make(tmp_path, "canon", factual=Factual.CANONICAL))
    ab = np.stack([t.ab for t in rec.triplets()])
    np.testing.assert_array_equal(ab[:, 0], np.broadcast_to(ab[0, 0], ab[:, 0].shape))
    assert np.abs(ab[:, -1] - ab[0, -1]).max() > 0  # only the confounders differ, and they show


def test_paper_mode_intervenes_mid_episode(paper_file):
    rec = open_recording(paper_file)
    T = TINY["horizon"]
    for t in rec.triplets():
        ep = rec.episode(t.factual_episode)
        assert t.factual_episode == t.counterfactual_episode and len(ep) == 2 * T - 1
        np.testing.assert_array_equal(t.ab, ep.observations[1 : T + 1])
        assert t.intervention.episode_step == T and t.intervention.intervention.scope == "step"
        goal = LAYOUT.slice("goal_block.cartesian_position")
        assert not np.array_equal(t.c[goal], t.ab[-1][goal])
        np.testing.assert_array_equal(t.d, ep.observations[T + 1 :])
    masses = [t.confounders["block_mass"] for t in rec.triplets()]
    assert masses[0] == masses[1] != masses[2]  # one mass per epoch of 2 triplets


def test_plain_mode_has_episodes_and_no_triplets(plain_file):
    rec = open_recording(plain_file)
    eps = list(rec.episodes())
    assert [len(e) for e in eps] == [25, 25] and not list(rec.triplets())
    assert all(e.role == "plain" for e in eps)


def test_plain_mode_new_goal_every_episode(tmp_path):
    rec = open_recording(
        make(
            tmp_path,
            "goals",
            mode=Mode.PLAIN,
            count=2,
            episode_steps=3,
            confounders=(),
            intervene=Target.GOAL_POSE,
        )
    )
    goals = [e.interventions[0].value_after for e in rec.episodes()]
    assert goals[0] != goals[1]


@pytest.mark.parametrize("mode", [Mode.COUNTERFACTUAL, Mode.PAPER])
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


def test_validate_catches_a_tampered_start_state(cf_file):
    rec = open_recording(cf_file)
    t = next(rec.triplets())
    rec.episode(t.counterfactual_episode).observations[0, LAYOUT.slice("tool_block.size")] += 0.1
    report = validate(rec)
    assert any("outside the intervened dims" in p for p in report.problems)


def test_a_triplets_intervention_is_cs_do_intervention_not_as_latched_goal(cf_file):
    rec = open_recording(cf_file)
    for t in rec.triplets():
        fact, cf = rec.episode(t.factual_episode), rec.episode(t.counterfactual_episode)
        ev = t.intervention
        assert ev.accepted and ev.intervention.target is Target.GOAL_POSE
        assert ev is cf.interventions[-1] or ev == cf.interventions[-1]
        c_goal = current_value(Target.GOAL_POSE, cf.initial_state)
        a_goal = current_value(Target.GOAL_POSE, fact.initial_state)
        np.testing.assert_allclose(ev.value_after, c_goal, atol=1e-9)
        assert not np.allclose(ev.value_after, a_goal)
        # A's own latched goal is an earlier event of C's episode, never the triplet's
        assert any(np.allclose(e.value_after, a_goal) for e in cf.interventions[:-1])


def test_paper_triplets_name_their_mid_episode_intervention(paper_file):
    for t in open_recording(paper_file).triplets():
        assert t.intervention.intervention.scope == "step"
        assert t.intervention.episode_step == len(t.ab)
        np.testing.assert_array_equal(np.asarray(t.intervention.observation, np.float32), t.c)
