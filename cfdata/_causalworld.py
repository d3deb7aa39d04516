"""The one place that imports CausalWorld, with the shim it needs on gym 0.26.

``causal_world.wrappers`` (and so the evaluation pipeline) subclass ``gym.GoalEnv``, which gym
0.22+ removed; aliasing it to ``gym.Env`` before the import is the only change needed.
"""

from __future__ import annotations

import contextlib
import importlib
import logging
import os
import sys
import warnings
from collections.abc import Iterator
from types import ModuleType

from cfdata.errors import MissingDependencyError

_INSTALL = (
    "install CausalWorld with: pip install --no-deps causal-world==1.2 "
    "(and its runtime needs: pip install 'pybullet>=3.2.7' gym==0.26.2 'numpy>=2' scipy "
    "matplotlib psutil), or run `make venv`"
)


@contextlib.contextmanager
def _quiet_fds() -> Iterator[None]:
    """Silence gym's banner and pybullet's C-level build-time line during the import."""
    sys.stdout.flush()
    sys.stderr.flush()
    saved = [os.dup(1), os.dup(2)]
    devnull = os.open(os.devnull, os.O_WRONLY)
    try:
        os.dup2(devnull, 1)
        os.dup2(devnull, 2)
        yield
    finally:
        os.dup2(saved[0], 1)
        os.dup2(saved[1], 2)
        for fd in (*saved, devnull):
            os.close(fd)


def causal_world() -> ModuleType:
    """Import ``causal_world`` (with the GoalEnv shim) or raise a one-line install hint."""
    if "causal_world.envs" in sys.modules:
        return sys.modules["causal_world"]
    try:
        with warnings.catch_warnings(), _quiet_fds():
            warnings.simplefilter("ignore")
            import gym

            if not hasattr(gym, "GoalEnv"):
                gym.GoalEnv = gym.Env
            module = importlib.import_module("causal_world")
            importlib.import_module("causal_world.envs")
            importlib.import_module("causal_world.task_generators")
    except Exception as exc:  # ImportError, or a broken install raising anything at import
        raise MissingDependencyError(f"CausalWorld is not usable ({exc}); {_INSTALL}") from None
    # CausalWorld logs a warning for every refused intervention; we raise typed errors instead.
    logging.getLogger().setLevel(max(logging.getLogger().level, logging.ERROR))
    return module


def import_gym_quietly() -> None:
    """Import gym, when installed, with its banner silenced: stable-baselines3 probes for it."""
    if "gym" in sys.modules:
        return
    with warnings.catch_warnings(), _quiet_fds(), contextlib.suppress(ImportError):
        warnings.simplefilter("ignore")
        import gym  # noqa: F401
