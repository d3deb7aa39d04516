"""Actors that drive rollouts: CausalWorld's pretrained PPO actors (in numpy), random, or SB3.

The pretrained actors ship in the causal-world wheel as stable-baselines v2 PPO2 zips (TensorFlow
1). Their policy is a small MLP stored as an npz, run here in numpy without TensorFlow:
``tanh(fc0) -> tanh(fc1) -> pi``, the deterministic action being ``pi`` clipped to [-1, 1].
"""

from __future__ import annotations

import io
import zipfile
from pathlib import Path

import numpy as np

from cfdata.base.errors import ConfigError
from cfdata.data.tasks import task_spec
from cfdata.sim.policy import Policy
from cfdata.sim.world import causal_world


class PretrainedActor:
    """A CausalWorld baseline PPO actor, run in numpy (float64, a few microseconds a step)."""

    _LAYERS = ("model/shared_fc0", "model/shared_fc1", "model/pi")

    def __init__(self, task: str) -> None:
        path = Path(causal_world().__file__).parent / "assets/baseline_actors"
        path = path / task_spec(task).pretrained_actor
        self.name = f"pretrained:{task}"
        try:
            with zipfile.ZipFile(path) as z:
                params = np.load(io.BytesIO(z.read("parameters")))
                weights = {k: params[k] for k in params.files}
        except (OSError, KeyError, zipfile.BadZipFile) as exc:
            raise ConfigError(f"cannot load the pretrained actor {path}: {exc}") from None
        #: (w (in, out), b (out,)) float64 per layer, as stored (TensorFlow's x @ w + b)
        self.layers = [
            (
                np.ascontiguousarray(weights[f"{layer}/w:0"], np.float64),
                np.ascontiguousarray(weights[f"{layer}/b:0"], np.float64),
            )
            for layer in self._LAYERS
        ]

    def act(self, obs: np.ndarray) -> np.ndarray:
        """obs (56,) -> action (9,) float32: tanh(fc0), tanh(fc1), pi, clipped to [-1, 1]."""
        (w0, b0), (w1, b1), (w2, b2) = self.layers
        x = np.asarray(obs, dtype=np.float64)
        h = np.tanh(x @ w0 + b0)
        h = np.tanh(h @ w1 + b1)
        return np.clip(h @ w2 + b2, -1.0, 1.0).astype(np.float32)


class RandomActor:
    """Uniform actions from its own seeded generator."""

    def __init__(self, seed: int, action_dim: int = 9) -> None:
        self.name = "random"
        self.rng = np.random.default_rng(seed)
        self.action_dim = action_dim

    def act(self, obs: np.ndarray) -> np.ndarray:
        return self.rng.uniform(-1.0, 1.0, self.action_dim).astype(np.float32)


class SB3Actor:
    """A stable-baselines3 model zip, acting deterministically. Loaded without unpickling
    (:mod:`cfdata.sim.sb3file`); ``trust_pickle`` lets SB3 unpickle what cannot be rebuilt, which
    runs code from the file."""

    def __init__(self, path: str | Path, trust_pickle: bool = False) -> None:
        # gymnasium: imported where used, not at start-up
        from cfdata.sim.sb3file import algorithm_of, load_agent

        path = Path(path)
        if not path.is_file():
            raise ConfigError(f"actor file {path} does not exist")
        self.model = load_agent(path, algorithm_of(path), trust_pickle, device="cpu")
        self.name = f"sb3:{path.name}"

    def act(self, obs: np.ndarray) -> np.ndarray:
        action, _ = self.model.predict(obs, deterministic=True)
        return np.asarray(action, dtype=np.float32)


def load_actor(spec: str, task: str, seed: int, trust_pickle: bool = False) -> Policy:
    """``"pretrained"``, ``"random"`` or the path of a stable-baselines3 ``.zip``."""
    if spec == "pretrained":
        return PretrainedActor(task)
    if spec == "random":
        return RandomActor(seed)
    if spec.endswith(".zip"):
        return SB3Actor(spec, trust_pickle)
    raise ConfigError(f"unknown actor {spec!r}: use pretrained, random or a path to an SB3 .zip")
