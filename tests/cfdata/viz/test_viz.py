"""``cfdata view``: the .rrd read back with rerun's own reader matches the recording."""

import subprocess
import sys

import numpy as np
import pytest

from cfdata.base.errors import MissingDependencyError
from cfdata.data.layout import LAYOUT
from cfdata.format.denormalise import Denormaliser
from cfdata.format.reader import open_recording
from cfdata.viz import require_rerun
from cfdata.viz.config import parse_indices
from cfdata.viz.rrd import pick
from cfdata.viz.scene import URDF_JOINTS, place
from tests import rrd
from tests.cli import invoke, one_line_error

POS = LAYOUT.slice("tool_block.cartesian_position")


@pytest.fixture(scope="module")
def cf_view(cf_file, tmp_path_factory):
    out = tmp_path_factory.mktemp("view") / "cf.rrd"
    r = invoke("cfdata", "view", cf_file, "--out", out)
    assert r.exit_code == 0, r.output
    return out


def test_view_logs_factual_and_counterfactual_windows_as_recorded(cf_file, cf_view):
    rec = open_recording(cf_file)
    denorm = Denormaliser.from_header(rec.header)
    triplets = list(rec.triplets())
    starts, gaps = place([len(t.ab) for t in triplets])
    store = rrd.recording(cf_view)
    for role, windows in (
        ("factual", [t.ab for t in triplets]),
        ("counterfactual", [np.concatenate([t.c[None], t.d]) for t in triplets]),
    ):
        steps, values = rrd.series(store, f"/plots/tool_block/cartesian_position/{role}")
        want = np.concatenate([denorm(w)[:, POS] for w in windows])
        want_steps = np.concatenate(
            [s + np.arange(len(w)) for s, w in zip(starts, windows, strict=True)]
        )
        np.testing.assert_array_equal(steps, want_steps)
        np.testing.assert_allclose(values, want, rtol=0, atol=1e-12)
        assert not set(steps) & set(gaps.tolist())
        # the robot is posed by the recorded joint positions: one transform per step and joint
        df, child = rrd.column(
            store, f"/{role}/robot/joints/{URDF_JOINTS[4]}", "Transform3D:child_frame"
        )
        assert len(df) == len(want) and child.iloc[0][0] == f"{role}/finger_middle_link_120"
        # the URDF's meshes are in the scene, in the robot's link frames
        mesh = f"/{role}/trifingeredu/visual_geometries/finger_upper_link_0/visual_0"
        _, frame = rrd.column(store, mesh, "CoordinateFrame:frame", index=None)
        assert frame.iloc[0][0] == f"{role}/finger_upper_link_0"
        # the block boxes are centred on the recorded positions
        df, centers = rrd.column(store, f"/{role}/block", "Boxes3D:centers")
        np.testing.assert_allclose(np.stack([c[0] for c in centers]), want, atol=1e-6)
    # the counterfactual start differs from the factual one where the intervention acted
    goal = LAYOUT.slice("goal_block.cartesian_position")
    assert any(not np.allclose(t.ab[0, goal], t.c[goal]) for t in triplets)
    df, text = rrd.column(store, "/events", "TextLog:text")
    assert len(df) == len(triplets) and all("do(goal_pose" in t[0] for t in text)
    views = rrd.views(cf_view)
    assert {k: views.pop(k) for k in ("/factual", "/counterfactual", "/events", "/key")} == {
        "/factual": "3D",
        "/counterfactual": "3D",
        "/events": "TextLog",
        "/key": "TextDocument",
    }
    _, key = rrd.column(store, "/key", "TextDocument:text", index=None)
    assert "**factual**: grey" in key.iloc[0][0] and "**counterfactual**: blue" in key.iloc[0][0]
    # one plot per variable that moves, and only those
    plotted = {c.name.split(":")[0].rsplit("/", 1)[0] for c in store.schema()}
    plotted = {p for p in plotted if p.startswith("/plots/")}
    assert "/plots/tool_block/cartesian_position" in plotted
    assert views == dict.fromkeys(plotted, "TimeSeries")


@pytest.mark.slow
def test_the_rrd_passes_rerun_verify_and_the_same_seed_gives_the_same_recording(
    fit_file, tmp_path, monkeypatch
):
    # rerun's default batcher would cut chunks every millisecond and at every row, at moments
    # the logging thread does not control (as a busy machine does with its 200 ms tick): the
    # writer's own batcher settings hold, so the same data gives the same chunks in the same order
    monkeypatch.setenv("RERUN_FLUSH_TICK_SECS", "0.001")
    monkeypatch.setenv("RERUN_FLUSH_NUM_BYTES", "1")
    outs = [tmp_path / f"{k}.rrd" for k in "abc"]
    for out, seed in zip(outs, (4, 4, 5), strict=True):
        r = invoke("cfdata", "view", fit_file, "--out", out, "--limit", 3, "--seed", seed)
        assert r.exit_code == 0, r.output
    cli = [sys.executable, "-m", "rerun", "rrd"]
    assert subprocess.run([*cli, "verify", outs[0]], capture_output=True).returncode == 0
    same = subprocess.run([*cli, "compare", outs[0], outs[1]], capture_output=True, text=True)
    assert same.returncode == 0, same.stderr[-2000:]
    assert subprocess.run([*cli, "compare", outs[0], outs[2]], capture_output=True).returncode != 0


def test_plain_recordings_show_their_episodes(plain_file, tmp_path):
    out = tmp_path / "plain.rrd"
    r = invoke("cfdata", "view", plain_file, "--out", out, "--triplets", "1")
    assert r.exit_code == 0, r.output
    ep = list(open_recording(plain_file).episodes())[1]
    denorm = Denormaliser.from_header(open_recording(plain_file).header)
    steps, values = rrd.series(rrd.recording(out), "/plots/tool_block/cartesian_position/episode")
    np.testing.assert_array_equal(steps, np.arange(len(ep.observations)))
    np.testing.assert_allclose(values, denorm(ep.observations)[:, POS], atol=1e-12)
    assert rrd.views(out)["/episode"] == "3D"


def test_bad_input_gives_one_line_and_keeps_existing_files(cf_file, cf_view, tmp_path):
    before = cf_view.read_bytes()
    assert "exists" in one_line_error(invoke("cfdata", "view", cf_file, "--out", cf_view))
    assert cf_view.read_bytes() == before
    assert "out of range" in one_line_error(
        invoke("cfdata", "view", cf_file, "--out", tmp_path / "x.rrd", "--triplets", "0,9")
    )
    assert "cannot read the indices" in one_line_error(
        invoke("cfdata", "view", cf_file, "--out", tmp_path / "x.rrd", "--triplets", "a")
    )
    assert ".rrd" in one_line_error(invoke("cfdata", "view", cf_file, "--out", tmp_path / "x.txt"))
    assert "no such recording" in one_line_error(invoke("cfdata", "view", tmp_path / "none.mcap"))
    assert not list(tmp_path.iterdir())


def test_spawn_without_a_display_says_so_after_writing(cf_file, tmp_path, monkeypatch):
    monkeypatch.delenv("DISPLAY", raising=False)
    monkeypatch.delenv("WAYLAND_DISPLAY", raising=False)
    out = tmp_path / "s.rrd"
    r = invoke("cfdata", "view", cf_file, "--out", out, "--spawn")
    assert r.exit_code == 0 and "Traceback" not in r.output  # the file is written: no failure
    assert "warning: no display to open the viewer on" in r.output
    assert out.is_file() and rrd.recording(out) is not None


def test_selection_helpers():
    assert parse_indices("2-4,7") == (2, 3, 4, 7)
    assert pick(10, None, 3, "triplet", "f") == [0, 1, 2]
    drawn = pick(10, None, 3, "triplet", "f", seed=1)
    assert drawn == pick(10, None, 3, "triplet", "f", seed=1) and drawn == sorted(drawn)
    assert pick(10, [3, 3, 1], 3, "triplet", "f") == [3, 1]


def test_a_missing_rerun_gives_one_line_with_what_to_install(cf_file, tmp_path, monkeypatch):
    monkeypatch.setitem(sys.modules, "rerun", None)  # what Python does for an absent package
    with pytest.raises(MissingDependencyError, match=r"pip install -e '\.\[viz\]'"):
        require_rerun()
    line = one_line_error(invoke("cfdata", "view", cf_file, "--out", tmp_path / "x.rrd"))
    assert "rerun-sdk 0.41 is not installed" in line
    assert not list(tmp_path.iterdir())
