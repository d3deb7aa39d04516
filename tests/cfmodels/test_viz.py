"""``cfmodels viz``: the logged truth equals the recording, the logged prediction the model's."""

import json

import numpy as np
import pytest
import torch

from cfdata.data.layout import LAYOUT
from cfdata.format.denormalise import Denormaliser
from cfdata.format.reader import open_recording
from cfdata.viz.scene import place, series_groups, series_path
from cfmodels import checkpoint, predict
from tests import rrd
from tests.cli import invoke, one_line_error

CHOSEN = [1, 4, 7]


@pytest.fixture(scope="module")
def viz_out(cf_model, fit_file, tmp_path_factory):
    out = tmp_path_factory.mktemp("viz") / "viz.rrd"
    r = invoke(
        "cfmodels", "viz", fit_file, "--model", cf_model, "--out", out, "--triplets", "1,4,7"
    )
    assert r.exit_code == 0, r.output
    assert "3 triplets" in r.output and "(z-units)" in r.output and f"rerun {out}" in r.output
    return out


def _expected(cf_model, fit_file):
    rec = open_recording(fit_file)
    denorm = Denormaliser.from_header(rec.header)
    ts = [list(rec.triplets())[i] for i in CHOSEN]
    model = checkpoint.load_model(cf_model).model
    ab = np.stack([t.ab for t in ts])
    c, d = np.stack([t.c for t in ts]), np.stack([t.d for t in ts])
    pred = predict.rollout(model, c, predict.infer_u(model, ab), d.shape[1])
    truth = [denorm(np.concatenate([t.c[None], t.d])) for t in ts]
    predicted = [denorm(np.concatenate([ci[None], p])) for ci, p in zip(c, pred, strict=True)]
    return truth, predicted, pred, d, model


def test_logged_truth_and_prediction_match_the_recording_and_the_model(cf_model, fit_file, viz_out):
    truth, predicted, pred, d, model = _expected(cf_model, fit_file)
    starts, _ = place([len(w) for w in truth])
    want_steps = np.concatenate([s + np.arange(len(w)) for s, w in zip(starts, truth, strict=True)])
    store = rrd.recording(viz_out)
    moving = model.moving.numpy()
    groups = series_groups(moving)
    assert groups
    for var, idx in groups:
        for name, windows in (("truth", truth), ("prediction", predicted)):
            steps, values = rrd.series(store, series_path(var, name))
            np.testing.assert_array_equal(steps, want_steps)
            np.testing.assert_allclose(values, np.concatenate(windows)[:, idx], atol=1e-9)
    # the prediction is not the truth (the test could fail), and starts from C exactly
    pos = LAYOUT.slice("tool_block.cartesian_position")
    assert not np.allclose(np.concatenate(truth)[:, pos], np.concatenate(predicted)[:, pos])
    # the per-step error is the model's z-unit MSE over the dims it predicts
    steps, err = rrd.series(store, "/plots/error/z")
    std = model.std.numpy()
    want = (((pred - d) / std)[..., moving] ** 2).mean(axis=-1)
    np.testing.assert_allclose(err[:, 0], want.ravel(), rtol=1e-5)
    assert steps.tolist() == [s + k for s in starts for k in range(1, len(truth[0]))]
    # boxes in the 3D view: truth and prediction centred where the plots say
    _, centers = rrd.column(store, "/world/prediction/block", "Boxes3D:centers")
    np.testing.assert_allclose(
        np.stack([c[0] for c in centers]), np.concatenate(predicted)[:, pos], atol=1e-6
    )
    df, text = rrd.column(store, "/events", "TextLog:text")
    assert df["step"].tolist() == starts and all("do(goal_pose" in t[0] for t in text)
    views = rrd.views(viz_out)
    assert views["/world"] == "3D" and views["/events"] == "TextLog"
    assert views["/plots/tool_block/cartesian_position"] == views["/plots/error/z"] == "TimeSeries"


def test_the_figure_is_written_beside_the_rrd(viz_out):
    png = viz_out.with_suffix(".png")
    assert png.read_bytes()[:8] == b"\x89PNG\r\n\x1a\n" and png.stat().st_size > 10_000


def test_bad_input_gives_one_line(
    stacking2_file, cf_model, fit_file, plain_file, viz_out, tmp_path
):
    out = tmp_path / "v.rrd"
    assert "no triplets" in one_line_error(
        invoke("cfmodels", "viz", plain_file, "--model", cf_model, "--out", out)
    )
    assert "out of range" in one_line_error(
        invoke("cfmodels", "viz", fit_file, "--model", cf_model, "--out", out, "--triplets", "12")
    )
    assert "exists" in one_line_error(
        invoke("cfmodels", "viz", fit_file, "--model", cf_model, "--out", viz_out)
    )
    other = tmp_path / "other"
    other.mkdir()
    obj = torch.load(cf_model / "model.pt", weights_only=True)
    obj["layout"] = json.dumps({**LAYOUT.to_json(), "dim": 73})
    torch.save(obj, other / "model.pt")
    assert "does not match the model" in one_line_error(
        invoke("cfmodels", "viz", fit_file, "--model", other, "--out", out)
    )
    assert "another observation layout" in one_line_error(
        invoke("cfmodels", "viz", stacking2_file, "--model", cf_model, "--out", out)
    )
    assert "no such model" in one_line_error(
        invoke("cfmodels", "viz", fit_file, "--model", tmp_path / "none", "--out", out)
    )
    assert not out.exists() and not out.with_suffix(".png").exists()


def test_every_output_is_checked_before_the_rrd_is_written(cf_model, fit_file, tmp_path):
    out = tmp_path / "v.rrd"
    (tmp_path / "folder.png").mkdir()
    for png, message in ((tmp_path / "folder.png", "is a folder"), (tmp_path / "f.jpg", ".png")):
        args = ("viz", fit_file, "--model", cf_model, "--out", out, "--png", png)
        assert message in one_line_error(invoke("cfmodels", *args))
        assert not out.exists() and not out.with_name("v.rrd.partial").exists()
    (tmp_path / "file").write_text("x")  # a file where the figure's folder should be
    args = ("viz", fit_file, "--model", cf_model, "--out", out, "--png", tmp_path / "file/x.png")
    assert "cannot write" in one_line_error(invoke("cfmodels", *args))
    assert not out.exists()
