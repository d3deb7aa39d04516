"""The test run's set-up.

The run: on every core by default where pytest-xdist is loaded (``-n auto --dist worksteal``;
``-n N`` or ``-p no:xdist`` choose otherwise), with ``HOME`` and ``XDG_CACHE_HOME`` in pytest's
temporary folder, one for the run that all its workers share (so the C++ loops of
:mod:`cfmodels.native` are built at most once a run, never into the user's cache, the other
workers waiting up to 30 minutes for that build; pip keeps the user's download cache).

Those builds live in a folder of the suite's own that outlasts the run (``$CAUSALCF_TEST_CACHE``,
by default ``~/.cache/causalcf-tests``; set it empty for a build of the run's own), linked from
the run's cache: one folder per key (the source text, torch, Python, platform) at the same path
from run to run, so that a run on an unchanged source builds nothing, and a changed source, or a
fresh machine, builds once; the build's own lock serialises runs that share it.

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
    kept = _kept_builds()
    mp.setenv("HOME", str(home))
    mp.setenv("XDG_CACHE_HOME", str(home / ".cache"))
    config.stash[_home] = home
    native = home / ".cache" / "causalcf" / "native"
    if kept is not None and not hasattr(config, "workerinput") and not native.exists():
        try:  # the builds live in the suite's folder, at one path from run to run
            kept.mkdir(parents=True, exist_ok=True)
            native.parent.mkdir(parents=True, exist_ok=True)
            native.symlink_to(kept, target_is_directory=True)
        except OSError:
            pass  # then this run builds in its own folder


def _kept_builds() -> Path | None:
    """The suite's own folder of built extensions (None: keep none)."""
    raw = os.environ.get("CAUSALCF_TEST_CACHE", str(Path("~/.cache/causalcf-tests").expanduser()))
    return Path(raw) / "native" if raw else None


@pytest.hookimpl(optionalhook=True)
def pytest_configure_node(node) -> None:  # noqa: ANN001 (xdist's WorkerController)
    """Each xdist worker gets the controller's home folder."""
    node.workerinput[HOME_KEY] = str(node.config.stash[_home])
