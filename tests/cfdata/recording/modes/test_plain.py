"""Plain recordings on the real CausalWorld: a new goal drawn at every reset, seeded per episode
by default; ``--intervene none`` records CausalWorld's default start every time and says so."""

from __future__ import annotations

import json
from dataclasses import replace
from pathlib import Path

import numpy as np
import pytest

from cfdata.cli import app
from cfdata.data.interventions import Space, Target, bounds
from cfdata.data.layout import LAYOUT
from cfdata.data.records import Episode
from cfdata.format.reader import open_recording
from cfdata.recording.config import NO_INTERVENTION, RecordConfig
from cfdata.sim.env import CausalWorldEnv
from tests.cli import invoke, one_line_error
from tests.helpers import make

GOAL = LAYOUT.slice("goal_block.cartesian_position")
NOTICE = "cfdata: all 3 episodes are identical"


def plain(folder: Path, name: str, *args) -> tuple[list[Episode], str]:
    """``cfdata record --mode plain`` of 4-step episodes: its episodes in order, and its stderr."""
    out = folder / f"{name}.mcap"
    r = invoke(app, "record", "--mode", "plain", "--episode-steps", 4, "--out", out, *args)
    assert r.exit_code == 0, r.output
    files = sorted(folder.glob(f"{name}-*of*.mcap")) or [out]
    eps = [ep for f in files for ep in open_recording(f).episodes()]
    return sorted(eps, key=lambda e: e.episode), r.stderr


def goals(eps: list[Episode]) -> list[tuple[float, ...]]:
    return [ep.interventions[0].value_after for ep in eps]


def same_bytes(a: list[Episode], b: list[Episode]) -> bool:
    return [e.observations.tobytes() for e in a] == [e.observations.tobytes() for e in b]


@pytest.fixture(scope="module")
def seed5(tmp_path_factory) -> tuple[list[Episode], str, Path]:
    folder = tmp_path_factory.mktemp("plain")
    eps, err = plain(folder, "s5", "--count", 3, "--seed", 5)
    return eps, err, folder / "s5.mcap"


def test_every_reset_draws_a_new_goal_from_space_a(seed5):
    eps, err, path = seed5
    assert [len(e) for e in eps] == [4, 4, 4]
    for ep in eps:
        (event,) = ep.interventions
        iv = event.intervention
        assert event.accepted and iv.target is Target.GOAL_POSE and iv.space is Space.A
        assert iv.scope == "start" and np.allclose(event.value_after, iv.value, atol=1e-9)
    assert len(set(goals(eps))) == 3
    firsts = [ep.observations[0] for ep in eps]
    for i in range(3):
        for j in range(i + 1, 3):
            assert not np.array_equal(firsts[i][GOAL], firsts[j][GOAL])
            outside = np.ones(LAYOUT.dim, bool)
            outside[GOAL], outside[LAYOUT.slice("goal_block.orientation")] = False, False
            np.testing.assert_array_equal(firsts[i][outside], firsts[j][outside])  # block: default
    env = CausalWorldEnv(seed=0)
    low, high = bounds(Target.GOAL_POSE, env.space_dict(Space.A))
    env.close()
    assert all(np.all(low <= g) and np.all(np.asarray(g) <= high) for g in goals(eps))
    assert "identical" not in err
    info = json.loads(invoke(app, "info", "--json", path).output)
    assert info["interventions"] == {"goal_pose": 3}
    assert open_recording(path).header.config["intervene"] == "goal_pose"


def test_the_same_seed_gives_the_same_bytes_another_seed_other_goals(seed5, tmp_path):
    eps, _, _ = seed5
    again, _ = plain(tmp_path, "again", "--count", 3, "--seed", 5)
    assert same_bytes(again, eps) and goals(again) == goals(eps)
    other, _ = plain(tmp_path, "other", "--count", 3, "--seed", 6)
    assert not set(goals(other)) & set(goals(eps))


def test_episode_k_depends_on_the_seed_and_k_only(seed5, tmp_path):
    eps, _, _ = seed5
    shards, _ = plain(tmp_path, "w", "--count", 3, "--seed", 5, "--workers", 2)
    assert [e.episode for e in shards] == [0, 1, 2] and same_bytes(shards, eps)
    fewer, _ = plain(tmp_path, "fewer", "--count", 2, "--seed", 5)
    assert same_bytes(fewer, eps[:2])


def test_intervene_none_records_the_default_start_every_time_and_says_so(tmp_path):
    eps, err = plain(tmp_path, "none", "--count", 3, "--seed", 5, "--intervene", "none")
    assert all(not ep.interventions for ep in eps)
    assert same_bytes(eps, [eps[0]] * 3)
    other, _ = plain(tmp_path, "none6", "--count", 3, "--seed", 6, "--intervene", "none")
    assert same_bytes(other, eps)  # the seed changes nothing: every start is the default one
    lines = [line for line in err.splitlines() if "identical" in line]
    assert len(lines) == 1 and lines[0].startswith(NOTICE) and "--intervene none" in lines[0]
    assert open_recording(tmp_path / "none.mcap").header.config["intervene"] is None


def test_the_config_keeps_none_and_defaults_to_a_goal(tmp_path):
    cfg = RecordConfig(mode="plain")
    assert cfg.intervene is Target.GOAL_POSE and cfg.to_json()["intervene"] == "goal_pose"
    none = RecordConfig(mode="plain", intervene=NO_INTERVENTION)
    assert none.do_target is None and none.to_json()["intervene"] is None
    assert replace(none, seed=3).do_target is None  # replace() runs __post_init__ again
    args = ("record", "--mode", "plain", "--confounders", "goal_pose", "--out", tmp_path / "x")
    assert "both a confounder and the do-intervention" in one_line_error(invoke(app, *args))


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
            mode="plain",
            count=2,
            episode_steps=3,
            confounders=(),
            intervene=Target.GOAL_POSE,
        )
    )
    goals = [e.interventions[0].value_after for e in rec.episodes()]
    assert goals[0] != goals[1]
