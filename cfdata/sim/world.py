"""The one place that imports and builds CausalWorld, for the environment adapter, the probing
twin and the evaluation pipeline alike.

``causal_world.wrappers`` (and so the evaluation pipeline) subclass ``gym.GoalEnv``, which gym
0.22+ removed; aliasing it to ``gym.Env`` before the import is the only change needed.

Example:
    >>> from cfdata.data.targets import Space
    >>> from cfdata.sim.world import WorldSpec
    >>> spec = WorldSpec("pushing")
    >>> world = spec.build(space=Space.AB, seed=0)
    >>> type(world).__name__, spec.task_params()["task_generator_id"]
    ('CausalWorld', 'pushing')
    >>> world.close()

    The evaluation pipeline takes the same ``spec.task_params()`` and ``spec.world_params()``.
"""

from __future__ import annotations

import contextlib
import importlib
import logging
import sys
import warnings
from dataclasses import dataclass
from types import ModuleType
from typing import Any

import numpy as np

from cfdata.base.errors import MissingDependencyError
from cfdata.base.install import install_hint
from cfdata.base.silence import quiet_fds
from cfdata.data.targets import Space
from cfdata.data.tasks import SKIP_FRAME, task_spec

_INSTALL = (
    "install CausalWorld with "
    + install_hint("causal_world", "pybullet", "gym", "numpy", "scipy", "psutil")
    + ", or run `make venv`"
)

#: CausalWorld reloads every URDF on every reset (its memory-clearing period is 1). Restoring the
#: saved empty stage instead is about 30x faster and gives bit-identical trajectories.
FAST_RESET_PERIOD = 2**62


def causal_world() -> ModuleType:
    """Import ``causal_world`` (with the GoalEnv shim) or raise a one-line install hint."""
    if "causal_world.envs" in sys.modules:
        return sys.modules["causal_world"]
    try:
        with warnings.catch_warnings(), quiet_fds(1, 2):
            warnings.simplefilter("ignore")
            import gym  # the old gym CausalWorld needs, only with CausalWorld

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


def evaluation_module() -> ModuleType:
    """``causal_world.evaluation`` (its pipeline and protocol base), imported with the shim."""
    causal_world()
    return importlib.import_module("causal_world.evaluation")


def benchmark(task: str) -> dict:
    """CausalWorld's benchmark of ``task``: its evaluation protocols P0-P11."""
    causal_world()
    # causal_world: importable only once causal_world() has set gym up
    from causal_world import benchmark as benchmarks

    task_spec(task)
    return getattr(benchmarks, f"{task.upper()}_BENCHMARK")


def import_gym_quietly() -> None:
    """Import gym, when installed, with its banner silenced: stable-baselines3 probes for it."""
    if "gym" in sys.modules:
        return
    with warnings.catch_warnings(), quiet_fds(1, 2), contextlib.suppress(ImportError):
        warnings.simplefilter("ignore")
        # gym: imported where used, not at start-up
        import gym  # noqa: F401


@dataclass(frozen=True)
class WorldSpec:
    """The CausalWorld of one task as this toolkit trains and evaluates in it: the paper's dense
    reward weights, skip_frame 3, joint-position actions, structured normalised observations.
    """

    task: str = "pushing"

    def task_params(self) -> dict[str, Any]:
        """``generate_task`` arguments (also the evaluation pipeline's ``task_params``)."""
        return {
            "task_generator_id": self.task,
            "dense_reward_weights": np.array(task_spec(self.task).dense_reward_weights),
            "fractional_reward_weight": 1,
        }

    def world_params(self) -> dict[str, Any]:
        """``CausalWorld`` arguments besides task and seed (the pipeline's ``world_params``)."""
        return {
            "skip_frame": SKIP_FRAME,
            "action_mode": "joint_positions",
            "observation_mode": "structured",
            "normalize_observations": True,
            "normalize_actions": True,
        }

    def build(self, space: Space | str = Space.A, seed: int = 0, fast_reset: bool = True):
        """A ``causal_world.envs.CausalWorld`` whose interventions are drawn from ``space``;
        ``fast_reset`` restores the saved stage instead of reloading URDFs (bit-identical)."""
        cw = causal_world()
        space = Space(space)
        generated = cw.task_generators.generate_task(
            variables_space=space.causal_world_name, **self.task_params()
        )
        world = cw.envs.CausalWorld(task=generated, seed=int(seed), **self.world_params())
        if fast_reset:
            world.get_task()._period_to_clear_memory = FAST_RESET_PERIOD
        return world
