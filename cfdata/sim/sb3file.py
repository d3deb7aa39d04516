"""Loading stable-baselines3 agents without unpickling anything from the file.

An SB3 zip keeps its weights as torch tensors (loaded with ``weights_only``) and its settings as
JSON, except a few entries that SB3 pickles (the spaces, the policy and buffer classes, the
schedule, the last observation). A pickle runs code on load, and a run folder may come from
anyone, so every pickled entry is rebuilt here from the readable JSON beside it (or from nothing:
state that acting and resuming do not need) and handed to SB3 as ``custom_objects``, which SB3
then never deserialises. A file with a pickled entry this module cannot rebuild is refused,
unless the caller passes ``trust_pickle`` (``--trust-pickle``: it runs code from the file).
Weights that are not plain tensors (a ``.pth`` entry holding pickled objects) are refused in
one line, ``trust_pickle`` or not: SB3 loads them with ``weights_only``.
"""

from __future__ import annotations

import importlib
import json
import pickle
import re
import zipfile
from collections import deque
from pathlib import Path
from typing import Any

import gymnasium as gym
import numpy as np

from cfdata.base.arrays import load_npz
from cfdata.base.errors import ConfigError
from cfdata.base.silence import no_warnings_from
from cfdata.sim.world import import_gym_quietly

_NUMBER = re.compile(r"-?inf|-?nan|[-+]?\d*\.?\d+(?:[eE][-+]?\d+)?")


class UnsafeAgentError(ConfigError):
    """An agent file that could only be loaded by unpickling (running code from) it."""


def _class(entry: dict, allowed: tuple[str, ...]) -> type:
    """An SB3 class named by a pickled class entry's readable fields (module and methods)."""
    module = entry.get("__module__", "")
    m = re.search(r"<function (\w+)\.__init__", str(entry.get("__init__", "")))
    if not module.startswith("stable_baselines3.") or m is None or m.group(1) not in allowed:
        raise UnsafeAgentError(f"unknown class in {module or '?'}")
    return getattr(importlib.import_module(module), m.group(1))


def _array(text: str, shape: list[int]) -> np.ndarray:
    if not isinstance(text, str) or "..." in text:
        raise UnsafeAgentError("a space whose bounds are not readable")
    values = np.array([float(v) for v in _NUMBER.findall(text)], np.float64)
    if values.size != int(np.prod(shape)):
        raise UnsafeAgentError("a space whose bounds do not match its shape")
    return values.reshape(shape)


def _box(entry: dict) -> gym.spaces.Box:
    if "Box" not in entry.get(":type:", ""):
        raise UnsafeAgentError(f"a space of type {entry.get(':type:')} (only Box is rebuilt)")
    shape = list(entry["_shape"])
    dtype = np.dtype(entry["dtype"])
    low = _array(entry["low"], shape)
    high = _array(entry["high"], shape)
    return gym.spaces.Box(low.astype(dtype), high.astype(dtype), shape, dtype)


def _sb3():

    import_gym_quietly()  # SB3 probes for gym, whose import prints a banner
    # torch, stable_baselines3: imported where used, not at start-up
    import stable_baselines3

    return stable_baselines3


def _schedule(value: float):
    # torch, stable_baselines3: imported where used, not at start-up
    from stable_baselines3.common.utils import ConstantSchedule, FloatSchedule

    return FloatSchedule(ConstantSchedule(float(value)))


def _rebuilders(data: dict) -> dict[str, Any]:
    _sb3()

    window = int(data.get("_stats_window_size", 100))
    return {
        "policy_class": lambda e: _class(
            e, ("SACPolicy", "MlpPolicy", "ActorCriticPolicy", "TD3Policy")
        ),
        "replay_buffer_class": lambda e: _class(e, ("ReplayBuffer",)),
        "rollout_buffer_class": lambda e: _class(e, ("RolloutBuffer",)),
        "observation_space": _box,
        "action_space": _box,
        "lr_schedule": lambda e: _schedule(data.get("learning_rate", 3e-4)),
        "train_freq": lambda e: 1,  # converted by SB3 on set-up; acting does not use it
        "clip_range": lambda e: _schedule(0.2),
        "_last_obs": lambda e: None,  # SB3 resets the environment when it is None
        "_last_episode_starts": lambda e: None,
        "_last_original_obs": lambda e: None,
        "ep_info_buffer": lambda e: deque(maxlen=window),
        "ep_success_buffer": lambda e: deque(maxlen=window),
    }


def custom_objects(path: Path) -> dict[str, Any]:
    """A replacement for every pickled entry of the SB3 zip at ``path``."""
    try:
        with zipfile.ZipFile(path) as z:
            data = json.loads(z.read("data"))
    except (OSError, KeyError, ValueError, zipfile.BadZipFile) as exc:
        raise ConfigError(f"{path}: not a stable-baselines3 agent ({exc})") from None
    rebuild = _rebuilders(data)
    out = {}
    for key, entry in data.items():
        if not (isinstance(entry, dict) and ":serialized:" in entry):
            continue
        if key not in rebuild:
            raise UnsafeAgentError(f"{path}: entry {key!r} can only be unpickled")
        try:
            out[key] = rebuild[key](entry)
        except UnsafeAgentError as exc:
            raise UnsafeAgentError(f"{path}: entry {key!r}: {exc}") from None
        except (KeyError, TypeError, ValueError) as exc:
            raise UnsafeAgentError(f"{path}: entry {key!r} is not readable ({exc})") from None
    return out


def algorithm_of(path: Path):
    """The SB3 algorithm class of an agent zip, from its policy's module (SAC by default)."""
    sb3 = _sb3()
    try:
        with zipfile.ZipFile(path) as z:
            module = json.loads(z.read("data")).get("policy_class", {}).get("__module__", "")
    except (OSError, KeyError, ValueError, zipfile.BadZipFile) as exc:
        raise ConfigError(f"{path}: not a stable-baselines3 agent ({exc})") from None
    family = module.split(".")[1] if module.count(".") >= 2 else "sac"
    names = {"sac": "SAC", "td3": "TD3", "ddpg": "DDPG", "common": "PPO"}
    return getattr(sb3, names.get(family, "SAC"))


def load_agent(path: Path, cls=None, trust_pickle: bool = False, **kwargs):
    """The SB3 model in ``path`` (``cls``: its algorithm, SAC by default), loaded without
    unpickling; ``trust_pickle`` lets SB3 unpickle what cannot be rebuilt (runs code from the
    file)."""
    if cls is None:
        cls = _sb3().SAC
    path = Path(path)
    if not path.is_file():
        raise ConfigError(f"{path}: no such agent file")
    try:
        objects = custom_objects(path)
    except UnsafeAgentError:
        if not trust_pickle:
            raise UnsafeAgentError(
                f"{path} holds pickled entries that cannot be rebuilt safely; pass "
                "--trust-pickle only if you trust the file (it runs code from it)"
            ) from None
        objects = {}
    try:
        with no_warnings_from("torch"):  # its notes on a .pth entry's pickle protocol
            return cls.load(path, custom_objects=objects, **kwargs)
    except pickle.UnpicklingError:  # a .pth entry that is not plain tensors: never unpickled
        raise UnsafeAgentError(
            f"{path} holds pickled objects in its weights (not plain tensors); refused, never "
            "loaded"
        ) from None
    except (ValueError, KeyError, RuntimeError, zipfile.BadZipFile) as exc:
        raise ConfigError(f"{path}: cannot load the agent ({type(exc).__name__}: {exc})") from None


def save_replay(model, path: Path) -> None:
    """The replay buffer as plain arrays (``.npz``; loaded with ``allow_pickle=False``)."""
    b = model.replay_buffer
    arrays = {k: getattr(b, k) for k in _BUFFER if getattr(b, k, None) is not None}
    tmp = path.with_name(path.name + ".tmp.npz")
    np.savez(tmp, pos=b.pos, full=b.full, **arrays)
    tmp.replace(path)


def load_replay(model, path: Path) -> None:
    b = model.replay_buffer
    try:
        f = load_npz(path)
        for k in _BUFFER:
            if k in f:
                array = f[k]  # read once: each item of the archive is read when asked for
                if getattr(b, k).shape != array.shape or array.dtype.kind not in "fiub":
                    raise ConfigError(f"{path}: replay buffer of another shape than the run's")
                getattr(b, k)[...] = array
                del array
        b.pos = int(f["pos"])
        b.full = bool(f["full"])
    except (OSError, ValueError, KeyError, EOFError, zipfile.BadZipFile) as exc:
        why = "it holds pickled objects, never loaded" if "pickle" in str(exc) else "unreadable"
        raise ConfigError(f"{path}: not a replay buffer of this toolkit ({why})") from None


_BUFFER = ("observations", "next_observations", "actions", "rewards", "dones", "timeouts")
