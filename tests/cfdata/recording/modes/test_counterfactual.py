"""``counterfactual`` mode on the real CausalWorld: A and C from one latched start, C's own
do-intervention named, the confounders fixed within a triplet."""

import numpy as np

from cfdata.data.interventions import Target, current_value
from cfdata.data.layout import LAYOUT
from cfdata.format.reader import open_recording
from cfdata.recording.config import Factual
from cfdata.recording.validate import intervened_variables, validate
from tests.helpers import TINY, make


def test_triplet_shapes_and_start_state_shared_except_intervened_dims(cf_file):
    triplets = list(open_recording(cf_file).triplets())
    assert len(triplets) == TINY["count"]
    T = TINY["horizon"]
    free = np.zeros(LAYOUT.dim, bool)
    for var in intervened_variables(triplets[0].intervention.intervention, LAYOUT):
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


def test_canonical_factual_starts_are_identical(tmp_path):
    rec = open_recording(make(tmp_path, "canon", factual=Factual.CANONICAL))
    ab = np.stack([t.ab for t in rec.triplets()])
    np.testing.assert_array_equal(ab[:, 0], np.broadcast_to(ab[0, 0], ab[:, 0].shape))
    assert np.abs(ab[:, -1] - ab[0, -1]).max() > 0  # only the confounders differ, and they show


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
