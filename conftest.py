"""The names the packages' doctests use, each made only for a doctest that names it: ``tmp`` (a
fresh folder), ``cf_file`` (a tiny real counterfactual recording) and ``model_dir`` (a CF model
fitted on a small one for one epoch)."""

from __future__ import annotations

from pathlib import Path

import pytest


@pytest.fixture(scope="session")
def doctest_cf_file(tmp_path_factory) -> Path:
    from cfdata.recording.config import RecordConfig
    from cfdata.recording.recorder import record

    out = tmp_path_factory.mktemp("doctest-recordings") / "cf.mcap"
    return record(RecordConfig(count=3, horizon=8, seed=7, out=out))[0]


@pytest.fixture(scope="session")
def doctest_model_dir(tmp_path_factory) -> Path:
    from cfdata.recording.config import RecordConfig
    from cfdata.recording.recorder import record
    from cfmodels.config import preset
    from cfmodels.fitting import fit

    folder = tmp_path_factory.mktemp("doctest-model")
    (data,) = record(RecordConfig(count=12, horizon=6, seed=3, out=folder / "fit.mcap"))
    cfg = preset("default", epochs=1, batch_size=4, val_fraction=0.25, holdout="none")
    return fit([data], cfg, folder / "model").out


@pytest.fixture(autouse=True)
def _doctest_names(request, tmp_path) -> None:
    if not isinstance(request.node, pytest.DoctestItem):
        return
    namespace = request.getfixturevalue("doctest_namespace")
    text = request.node.dtest.docstring or ""
    namespace["tmp"] = tmp_path
    if "cf_file" in text:
        namespace["cf_file"] = request.getfixturevalue("doctest_cf_file")
    if "model_dir" in text:
        namespace["model_dir"] = request.getfixturevalue("doctest_model_dir")
