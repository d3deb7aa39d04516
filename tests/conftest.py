"""Shared fixtures: tiny real recordings made once per test session."""

from __future__ import annotations

import os
import subprocess
import sys
from pathlib import Path

import pytest

from cfdata.recording.config import NO_INTERVENTION
from tests.helpers import fit_model, make, once


@pytest.fixture(scope="session")
def shared_dir(tmp_path_factory) -> Path:
    """A folder of this run that every xdist worker shares (the run's own temporary folder;
    the session's without xdist): what the session fixtures make, made once (``once``)."""
    base = tmp_path_factory.getbasetemp()
    root = base.parent if os.environ.get("PYTEST_XDIST_WORKER") else base
    (root / "shared").mkdir(exist_ok=True)
    return root / "shared"


@pytest.fixture(scope="session")
def rec_dir(shared_dir) -> Path:
    (shared_dir / "recordings").mkdir(exist_ok=True)
    return shared_dir / "recordings"


def _recording(rec_dir: Path, name: str, **kw) -> Path:
    return once(rec_dir / f"{name}.mcap", lambda: make(rec_dir, name, **kw))


@pytest.fixture(scope="session")
def cf_file(rec_dir) -> Path:
    return _recording(rec_dir, "cf")


@pytest.fixture(scope="session")
def paper_file(rec_dir) -> Path:
    return _recording(rec_dir, "paper", mode="paper", paper_epoch=2)


@pytest.fixture(scope="session")
def plain_file(rec_dir) -> Path:
    """Two plain episodes from CausalWorld's default start (no intervention at reset)."""
    return _recording(
        rec_dir,
        "plain",
        mode="plain",
        count=2,
        episode_steps=25,
        confounders=(),
        intervene=NO_INTERVENTION,
    )


@pytest.fixture(scope="session")
def fit_file(rec_dir) -> Path:
    """12 counterfactual pushing triplets, T = 6: enough to split and fit on."""
    return _recording(rec_dir, "fit", count=12, horizon=6, seed=3)


@pytest.fixture(scope="session")
def picking_file(rec_dir) -> Path:
    return _recording(rec_dir, "picking", count=4, horizon=6, task="picking")


@pytest.fixture(scope="session")
def stacking2_file(rec_dir) -> Path:
    """12 counterfactual stacking2 triplets (K = 2 blocks), T = 6: enough to split and fit on."""
    return _recording(rec_dir, "stacking2", count=12, horizon=6, seed=3, task="stacking2")


@pytest.fixture(scope="session")
def cf_model(fit_file, shared_dir) -> Path:
    """A pushing CF model folder."""
    out = shared_dir / "cf-model-pushing"
    return once(out, lambda: fit_model([fit_file], out))


@pytest.fixture(scope="session")
def stacking2_cf_model(stacking2_file, shared_dir) -> Path:
    """A stacking2 CF model folder (K = 2 blocks)."""
    out = shared_dir / "cf-model-stacking2"
    return once(out, lambda: fit_model([stacking2_file], out))


@pytest.fixture(scope="session")
def picking_cf_model(picking_file, shared_dir) -> Path:
    out = shared_dir / "cf-model-picking"
    return once(out, lambda: fit_model([picking_file], out))


@pytest.fixture(scope="session", autouse=True)
def _triplet_cache(tmp_path_factory):
    """Point cfmodels' triplet cache at a temporary folder for the whole session."""
    with pytest.MonkeyPatch.context() as mp:
        mp.setenv("CFMODELS_CACHE", str(tmp_path_factory.mktemp("triplet-cache")))
        yield


@pytest.fixture(scope="session", autouse=True)
def _rerun_analytics_off(tmp_path_factory):
    """Rerun's SDK and CLI keep their analytics switch in $XDG_CONFIG_HOME/rerun: the tests use
    a temporary one, switched off with rerun's own command, and never touch the user's."""
    config, data = tmp_path_factory.mktemp("xdg-config"), tmp_path_factory.mktemp("xdg-data")
    with pytest.MonkeyPatch.context() as mp:
        mp.setenv("XDG_CONFIG_HOME", str(config))
        mp.setenv("XDG_DATA_HOME", str(data))
        subprocess.run(
            [sys.executable, "-m", "rerun", "analytics", "disable"], check=True, capture_output=True
        )
        assert '"analytics_enabled":false' in (config / "rerun" / "analytics.json").read_text()
        yield


# Every Ray address on the loopback (Ray otherwise swaps 127.0.0.1 for the machine's address);
# read when ray is first imported. Token authentication stays on; usage statistics off.
os.environ["RAY_ENABLE_WINDOWS_OR_OSX_CLUSTER"] = "0"
os.environ.setdefault("RAY_USAGE_STATS_ENABLED", "0")


@pytest.fixture()
def cluster():
    """An in-process Ray cluster of two nodes of one CPU each; yields (cluster, worker node)."""
    import ray
    from ray.cluster_utils import Cluster

    c = Cluster(
        initialize_head=True,
        head_node_args={"num_cpus": 1, "include_dashboard": False, "node_ip_address": "127.0.0.1"},
    )
    worker = c.add_node(num_cpus=1, node_ip_address="127.0.0.1")
    ray.init(address=c.address, log_to_driver=False)
    try:
        yield c, worker
    finally:
        ray.shutdown()
        c.shutdown()
