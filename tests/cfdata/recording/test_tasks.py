"""Recording reaching, pick_and_place and stacking2 in every mode, validated against a replay;
stacking2's do-interventions change one block, named in the recording."""

import numpy as np
import pytest

from cfdata.data.interventions import current_value
from cfdata.data.targets import Target
from cfdata.format.reader import open_recording
from cfdata.recording.validate import validate
from tests.cli import invoke, one_line_error
from tests.helpers import make

MODES = {
    "counterfactual": {},
    "plain": {"episode_steps": 12},
    "paper": {"paper_epoch": 2},
}


#: Paper mode latches a block's mass: reaching has none (its refusal is tested below).
CASES = [
    (task, mode)
    for task in ("reaching", "pick_and_place", "stacking2")
    for mode in MODES
    if (task, mode) != ("reaching", "paper")
]


@pytest.mark.parametrize(("task", "mode"), CASES)
def test_every_mode_records_each_task_and_validates_against_a_replay(task, mode, tmp_path):
    kw = {"count": 2, "horizon": 5, **MODES[mode]}
    path = make(tmp_path, f"{task}-{mode}", task=task, mode=mode, **kw)
    rec = open_recording(path)
    assert rec.task == task and rec.layout.dim == rec.header.dim
    report = validate(rec, resimulate=2)
    assert report.ok, report.problems
    assert report.resimulated == 2 and report.max_deviation == 0.0


def test_reaching_refuses_what_it_has_no_object_for(tmp_path):
    out = tmp_path / "r.mcap"
    base = ("cfdata", "record", "--task", "reaching", "--count", "1", "--out", out)
    assert "no object for block_mass" in one_line_error(
        invoke(*base, "--confounders", "block_mass")
    )
    assert "has no block" in one_line_error(invoke(*base, "--mode", "paper"))
    assert not out.exists()


def test_stacking2_latches_each_blocks_mass(tmp_path):
    rec = open_recording(make(tmp_path, "conf", task="stacking2", count=2, horizon=4))
    for t in rec.triplets():
        assert set(t.confounders) == {
            "tool_block_1.block_mass",
            "tool_block_2.block_mass",
            "floor_friction",
        }
        start = rec.episode(t.counterfactual_episode).initial_state
        for block in ("tool_block_1", "tool_block_2"):
            mass = t.confounders[f"{block}.block_mass"]
            assert current_value(Target.BLOCK_MASS, start, block) == mass


def test_a_stacking2_do_intervention_changes_one_blocks_mass_in_c(tmp_path):
    path = make(
        tmp_path,
        "mass",
        task="stacking2",
        count=4,
        horizon=4,
        intervene="block_mass",
        confounders=(Target.FLOOR_FRICTION,),
    )
    rec = open_recording(path)
    assert validate(rec).ok
    done = set()
    for link in rec.triplet_links():
        t = rec.triplet_of(link)
        iv = t.intervention.intervention
        assert link.intervention_target == iv.label == f"{iv.obj}.block_mass"
        other = {"tool_block_1": "tool_block_2", "tool_block_2": "tool_block_1"}[iv.obj]
        a = rec.episode(t.factual_episode).initial_state
        c = rec.episode(t.counterfactual_episode).initial_state
        assert current_value(Target.BLOCK_MASS, c, iv.obj) == iv.value  # do(mass of one block)
        assert current_value(Target.BLOCK_MASS, a, iv.obj) != iv.value
        assert current_value(Target.BLOCK_MASS, a, other) == current_value(
            Target.BLOCK_MASS, c, other
        )
        np.testing.assert_array_equal(t.ab[0], t.c)  # mass is not observed: one start
        done.add(iv.obj)
    assert done == {"tool_block_1", "tool_block_2"}  # the block is drawn per triplet


@pytest.mark.parametrize("task", ["stacking2", "pick_and_place"])
def test_a_block_pose_do_intervention_moves_that_block_only(task, tmp_path):
    path = make(tmp_path, f"{task}-pose", task=task, count=3, horizon=4, intervene="block_pose")
    rec = open_recording(path)
    assert validate(rec).ok  # A and C differ only on the moved block's pose
    lay = rec.layout
    for t in rec.triplets():
        moved = t.intervention.intervention.object_name
        pos = lay.slice(f"{moved}.cartesian_position")
        assert np.abs(t.ab[0, pos] - t.c[pos]).max() > 1e-3
        for other in (b.prefix for b in lay.of_kind("object") if b.prefix != moved):
            kept = lay.slice(f"{other}.cartesian_position")
            np.testing.assert_array_equal(t.ab[0, kept], t.c[kept])


def test_validate_finds_a_mass_do_intervention_that_c_does_not_hold(tmp_path):
    import copy
    from dataclasses import replace

    from cfdata.recording.validate import _do_problems

    path = make(
        tmp_path,
        "tamper",
        task="stacking2",
        count=1,
        horizon=4,
        intervene="block_mass",
        confounders=(Target.FLOOR_FRICTION,),
    )
    rec = open_recording(path)
    t = next(rec.triplets())
    assert _do_problems(rec, t) == []
    done = t.intervention.intervention.obj
    other = {"tool_block_1": "tool_block_2", "tool_block_2": "tool_block_1"}[done]
    c = rec.episode(t.counterfactual_episode)

    class Tampered:
        layout = rec.layout

        def __init__(self, block):
            self.state = copy.deepcopy(c.initial_state)
            self.state[block]["mass"] += 0.01

        def episode(self, i):
            ep = rec.episode(i)
            return replace(ep, initial_state=self.state) if i == c.episode else ep

    (problem,) = _do_problems(Tampered(other), t)
    assert f"{other}.block_mass differs between A and C" in problem
    (problem,) = _do_problems(Tampered(done), t)
    assert f"{done}.block_mass is" in problem and "in C's start" in problem
