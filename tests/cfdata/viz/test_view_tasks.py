"""``cfdata view`` of the other tasks: every shape of the layout in the 3D scene, posed by the
recording (reaching's fingertip goals as spheres, stacking2's two blocks and their trails)."""

import numpy as np

from cfdata.data.shapes import shapes
from cfdata.format.denormalise import Denormaliser
from cfdata.format.reader import open_recording
from tests import rrd
from tests.cli import invoke
from tests.helpers import make


def _view(path, tmp_path):
    out = tmp_path / "v.rrd"
    r = invoke("cfdata", "view", path, "--out", out)
    assert r.exit_code == 0, r.output
    return rrd.recording(out)


def test_reachings_goals_are_spheres_at_the_recorded_positions(tmp_path):
    path = make(tmp_path, "reach", task="reaching", count=2, horizon=4)
    store = _view(path, tmp_path)
    rec = open_recording(path)
    denorm = Denormaliser.from_header(rec.header)
    first = denorm(next(rec.triplets()).ab)  # the factual window of the first triplet
    for s in shapes(rec.layout):
        _, centers = rrd.column(store, f"/factual/{s.name}", "Ellipsoids3D:centers")
        np.testing.assert_allclose(centers.iloc[0][0], s.positions(first)[0], atol=1e-6)
        _, half = rrd.column(store, f"/factual/{s.name}", "Ellipsoids3D:half_sizes")
        np.testing.assert_allclose(half.iloc[0][0], [0.015] * 3, atol=1e-7)


def test_stacking2s_blocks_each_have_a_box_and_a_trail(stacking2_file, tmp_path):
    store = _view(stacking2_file, tmp_path)
    rec = open_recording(stacking2_file)
    denorm = Denormaliser.from_header(rec.header)
    windows = [denorm(np.concatenate([t.c[None], t.d])) for t in rec.triplets()]  # all 12
    for s in shapes(rec.layout):
        _, centers = rrd.column(store, f"/counterfactual/{s.name}", "Boxes3D:centers")
        got = np.stack([row[0] for row in centers])
        np.testing.assert_allclose(got, np.concatenate(windows)[:, s.position], atol=1e-6)
        if s.kind != "object":
            continue
        _, strips = rrd.column(store, f"/counterfactual/trail/{s.name}", "LineStrips3D:strips")
        np.testing.assert_allclose(
            np.stack(strips.iloc[0][0]), windows[0][:, s.position], atol=1e-6
        )
        assert len(strips) == len(windows)  # one trail a window
