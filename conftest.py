"""The test run's set-up.

The run: on every core by default where pytest-xdist is loaded (``-n auto --dist worksteal``;
``-n N`` or ``-p no:xdist`` choose otherwise), with ``HOME`` and ``XDG_CACHE_HOME`` in pytest's
temporary folder, one for the run that all its workers share (so the C++ loops of
:mod:`cfmodels.native` are built once a run, never into the user's cache, the other workers
waiting up to 30 minutes for that build; pip keeps the user's download cache).

The packages' doctests make what they use in their own lines (a reader can paste them)."""

from __future__ import annotations

import os
from pathlib import Path

import pytest

#: The run's home folder, handed from the controller to each xdist worker.
HOME_KEY = "causalcf_home"
_home = pytest.StashKey[Path]()


@pytest.hookimpl(tryfirst=True)
def pytest_cmdline_main(config: pytest.Config) -> None:
    """``-n auto --dist worksteal`` unless ``-n`` was given (before xdist reads them)."""
    if not config.pluginmanager.hasplugin("xdist") or hasattr(config, "workerinput"):
        return
    if config.option.numprocesses is None:
        config.option.numprocesses = "auto"
        if config.option.dist == "no":
            config.option.dist = "worksteal"


@pytest.hookimpl(trylast=True)
def pytest_configure(config: pytest.Config) -> None:
    """``HOME`` and ``XDG_CACHE_HOME`` in the run's temporary folder, before any test runs."""
    if hasattr(config, "workerinput"):
        home = Path(config.workerinput[HOME_KEY])
    else:
        home = config._tmp_path_factory.getbasetemp() / "home"
    (home / ".cache").mkdir(parents=True, exist_ok=True)
    mp = pytest.MonkeyPatch()
    config.add_cleanup(mp.undo)
    if "PIP_CACHE_DIR" not in os.environ:  # downloads stay cached (the base install's test)
        user_cache = os.environ.get("XDG_CACHE_HOME") or Path("~/.cache").expanduser()
        mp.setenv("PIP_CACHE_DIR", str(Path(user_cache) / "pip"))
    if "CFMODELS_NATIVE_TIMEOUT" not in os.environ:  # workers wait for one slow build
        mp.setenv("CFMODELS_NATIVE_TIMEOUT", "1800")
    mp.setenv("HOME", str(home))
    mp.setenv("XDG_CACHE_HOME", str(home / ".cache"))
    config.stash[_home] = home


@pytest.hookimpl(optionalhook=True)
def pytest_configure_node(node) -> None:  # noqa: ANN001 (xdist's WorkerController)
    """Each xdist worker gets the controller's home folder."""
    node.workerinput[HOME_KEY] = str(node.config.stash[_home])
