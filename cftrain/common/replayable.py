"""An exact resume of a SAC run from a checkpoint, bit for bit the run that was never stopped.

A checkpoint taken during ``learn`` (in a callback's ``on_step``) falls mid-episode, after the
environment stepped and before SB3 stored the transition and trained on it. What it takes to
continue exactly from there, kept beside the checkpoint (``resume.json`` and ``resume.npz``, plain
data, never a pickle):

- the episode in progress, made reproducible by :class:`Replayable` (the outermost wrapper):
  the state of every random generator the environment chain draws from at a reset, taken just
  before the episode's reset, and the actions since; on resume a fresh chain gets the
  generators, one reset and the actions again (the simulator is deterministic), which also
  rebuilds every wrapper's state (time limit, monitor, the representation's window);
- the pending transition (the observation before the step, the action, reward, done, the
  terminal observation and the time-limit flag), stored on resume as SB3 would have stored it,
  followed by the gradient steps SB3 would have taken after it;
- the random states of torch, numpy's global generator (SB3's replay sampling) and the action
  space (SB3's warm-up actions).

Checked on resume: the replayed observation must equal the recorded one bit for bit, else the
resume is refused in one line.
"""

from __future__ import annotations

import json
from pathlib import Path

import gymnasium as gym
import numpy as np
import torch

from cfdata.base import jsonfile
from cfdata.base.arrays import load_npz
from cfdata.base.errors import ConfigError

STATE_FILE = "resume.json"
ARRAYS_FILE = "resume.npz"
#: SB3's private members a resume reads, writes or calls (off-policy algorithms: SAC, TD3);
#: ``tests/cftrain/common/test_replayable.py`` fails in one line naming any that SB3 no longer has,
#: and pyproject.toml bounds stable-baselines3 below its next minor release.
SB3_PRIVATE = (
    "_last_obs",
    "_last_episode_starts",
    "_episode_num",
    "_total_timesteps",
    "_store_transition",
    "_update_current_progress_remaining",
)


def _generators(env: gym.Env) -> list[np.random.Generator]:
    """Every ``rng`` Generator of the wrapper chain (and of a wrapper's ``rep``), outer first."""
    out = []
    node = env
    while node is not None:
        for owner in (node, getattr(node, "rep", None)):
            rng = getattr(owner, "rng", None)
            if isinstance(rng, np.random.Generator) and all(rng is not g for g in out):
                out.append(rng)
        node = getattr(node, "env", None)
    return out


class Replayable(gym.Wrapper):
    """Keeps what replays the episode in progress: the generators' states before its reset and
    the actions since (A,) each."""

    def __init__(self, env: gym.Env) -> None:
        super().__init__(env)
        self.start: list[dict] = []
        self.actions: list[np.ndarray] = []

    def reset(self, **kwargs):
        self.start = [g.bit_generator.state for g in _generators(self.env)]
        self.actions = []
        return self.env.reset(**kwargs)

    def step(self, action):
        self.actions.append(np.array(action, np.float32))
        return self.env.step(action)

    def replay(self, start: list[dict], actions: np.ndarray, vec_env):
        """Bring a fresh chain to the recorded moment through ``vec_env`` (the DummyVecEnv that
        wraps it, so that resets happen as in training); the last observation (1, D)."""
        generators = _generators(self.env)
        if len(generators) != len(start):
            raise ConfigError("the checkpoint's environment has other random generators")
        for g, state in zip(generators, start, strict=True):
            g.bit_generator.state = state
        obs = vec_env.reset()
        for a in actions:
            obs, *_ = vec_env.step(a[None])
        return obs


def _to_json(value):
    """numpy's legacy state tuple and bit-generator dicts as JSON (big ints stay ints)."""
    if isinstance(value, np.ndarray):
        return {"array": value.tolist(), "dtype": str(value.dtype)}
    if isinstance(value, tuple | list):
        return [_to_json(v) for v in value]
    if isinstance(value, dict):
        return {k: _to_json(v) for k, v in value.items()}
    if isinstance(value, np.integer | np.floating):
        return value.item()
    return value


def _from_json(value):
    if isinstance(value, dict) and set(value) == {"array", "dtype"}:
        return np.array(value["array"], dtype=value["dtype"])
    if isinstance(value, list):
        return [_from_json(v) for v in value]
    if isinstance(value, dict):
        return {k: _from_json(v) for k, v in value.items()}
    return value


def save(model, folder: Path, pending: dict | None) -> None:
    """The resume state of ``model`` now (``pending``: the transition SB3 has not stored yet:
    ``last_obs``, ``buffer_action``, ``new_obs``, ``reward``, ``done``, ``infos``)."""
    env = model.get_env().envs[0]
    if not isinstance(env, Replayable):
        return
    arrays = {
        "actions": np.stack(env.actions) if env.actions else np.zeros((0, 0), np.float32),
        "torch_rng": torch.get_rng_state().numpy(),
        "last_episode_starts": np.asarray(model._last_episode_starts),
    }
    state = {
        "generators": _to_json(env.start),
        "numpy_global": _to_json(np.random.get_state()),
        "action_space": _to_json(model.action_space.np_random.bit_generator.state),
        "pending": None,
    }
    if pending is not None:
        info = pending["infos"][0]
        arrays.update(
            last_obs=np.asarray(pending["last_obs"]),
            buffer_action=np.asarray(pending["buffer_action"]),
            new_obs=np.asarray(pending["new_obs"]),
            reward=np.asarray(pending["reward"]),
            done=np.asarray(pending["done"]),
        )
        if info.get("terminal_observation") is not None:
            arrays["terminal_observation"] = np.asarray(info["terminal_observation"])
        state["pending"] = {"truncated": bool(info.get("TimeLimit.truncated", False))}
    else:
        arrays["last_obs"] = np.asarray(model._last_obs)
    np.savez(folder / ARRAYS_FILE, **arrays)
    jsonfile.write(folder / STATE_FILE, state)


def restore(model, folder: Path, total_steps: int) -> bool:
    """Continue ``model`` (loaded, its buffer too, on a fresh environment) exactly where the
    checkpoint ``folder`` was taken; False when the checkpoint holds no resume state."""
    if not (folder / STATE_FILE).is_file():
        return False
    try:
        state = json.loads((folder / STATE_FILE).read_text())
        arrays = dict(load_npz(folder / ARRAYS_FILE))
    except (OSError, ValueError, KeyError) as exc:
        raise ConfigError(f"{folder}: unreadable resume state ({type(exc).__name__})") from None
    vec_env = model.get_env()
    env = vec_env.envs[0]
    obs = env.replay(_from_json(state["generators"]), arrays["actions"], vec_env)
    pending = state["pending"]
    if pending is not None:
        info = {"TimeLimit.truncated": pending["truncated"]}
        if "terminal_observation" in arrays:
            info["terminal_observation"] = arrays["terminal_observation"]
        model._last_obs = arrays["last_obs"]
        new_obs = arrays["new_obs"]
        model._store_transition(
            model.replay_buffer,
            arrays["buffer_action"],
            new_obs,
            arrays["reward"],
            arrays["done"],
            [info],
        )
        model._episode_num += int(arrays["done"].sum())
        model._last_episode_starts = arrays["done"]
    else:
        new_obs = arrays["last_obs"]
        model._last_obs = new_obs
        model._last_episode_starts = arrays["last_episode_starts"]
    if not np.array_equal(obs, new_obs):
        raise ConfigError(f"{folder}: the replayed episode differs from the recorded one")
    torch.set_rng_state(torch.from_numpy(arrays["torch_rng"]))
    np.random.set_state(tuple(_from_json(state["numpy_global"])))
    model.action_space.np_random.bit_generator.state = _from_json(state["action_space"])
    model._total_timesteps = total_steps
    if pending is not None:
        model._update_current_progress_remaining(model.num_timesteps, total_steps)
        every = model.train_freq.frequency  # steps a rollout collects before SB3 trains
        ends_rollout = model.num_timesteps % every == 0  # checkpoints fall on multiples of it
        if ends_rollout and model.num_timesteps > model.learning_starts:  # SB3's next move
            steps = model.gradient_steps if model.gradient_steps >= 0 else every
            if steps > 0:
                model.train(batch_size=model.batch_size, gradient_steps=steps)
    return True
