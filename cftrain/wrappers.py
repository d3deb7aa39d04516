"""Gymnasium wrappers that give SAC its task variant and its causal representation.

Nothing in CausalWorld is edited: the representation is appended by an observation wrapper,
the goal curriculum is a reset wrapper over :class:`cfdata.env.CausalWorldEnv`.
"""

from __future__ import annotations

import gymnasium as gym
import numpy as np

from cfdata.actors import Actor
from cfdata.errors import ConfigError
from cfdata.interventions import Space, Target
from cfdata.rollout import window


class NewGoalEveryReset(gym.Wrapper):
    """A new goal drawn from ``space`` with the environment's own generator at every reset (the
    reference's "goal intervention every reset"), latched into the episode's start."""

    def __init__(self, env: gym.Env, space: Space = Space.A) -> None:
        super().__init__(env)
        self.space = space

    def reset(self, *, seed: int | None = None, options: dict | None = None):
        if seed is not None:  # seed the generator before drawing from it
            self.env.reset(seed=seed)
        goal = self.unwrapped.sample(Target.GOAL_POSE, self.space)
        return self.env.reset(options={**(options or {}), "interventions": [goal]})


class RepresentationObservation(gym.ObservationWrapper):
    """Appends a representation ``rep`` (R,) to every observation: (D,) -> (D + R,) float32."""

    def __init__(self, env: gym.Env, rep: np.ndarray) -> None:
        super().__init__(env)
        self.rep = self._checked(rep, None)
        dim = env.observation_space.shape[0] + len(self.rep)
        self.observation_space = gym.spaces.Box(-np.inf, np.inf, (dim,), np.float32)

    @staticmethod
    def _checked(rep: np.ndarray, width: int | None) -> np.ndarray:
        rep = np.asarray(rep, dtype=np.float32)
        if rep.ndim != 1 or (width is not None and len(rep) != width):
            want = f"({width},)" if width is not None else "a vector"
            raise ConfigError(f"representation must be {want}, got shape {rep.shape}")
        if not np.isfinite(rep).all():
            raise ConfigError("representation has non-finite values")
        return rep

    def set_representation(self, rep: np.ndarray) -> None:
        """Replace the appended vector (same width)."""
        self.rep = self._checked(rep, len(self.rep))

    def update(self, representation) -> None:
        """A refitted CF model (:class:`cfmodels.CausalRepresentation`): its constant U from now
        on."""
        self.set_representation(representation.constant)

    def observation(self, observation: np.ndarray) -> np.ndarray:
        return np.concatenate([observation, self.rep]).astype(np.float32)


class EpisodeRepresentation(RepresentationObservation):
    """U inferred per episode: at every reset, ``probe`` acts for T-1 steps from the episode's
    start, the CF model's encoder turns that window (T, D) into U, and the episode restarts from
    exactly the same start (the latched start state) with U appended to every observation.

    ``encoder(window (T, D)) -> (R,)``, e.g. ``cfmodels.rep.CausalRepresentation.infer``.
    Wrap ``Monitor`` outside this wrapper so that the probing steps are not counted.
    """

    def __init__(self, env, encoder, horizon: int, probe: Actor, initial: np.ndarray) -> None:
        super().__init__(env, initial)
        self.encoder = encoder
        self.horizon = horizon
        self.probe = probe
        self.probe_steps = 0

    def update(self, representation) -> None:
        """A refitted CF model: its encoder from the next episode on (this episode keeps its U,
        the one the agent has been acting with)."""
        self.encoder = representation.infer

    def reset(self, *, seed: int | None = None, options: dict | None = None):
        obs, _ = self.env.reset(seed=seed, options=options)
        ab = window(lambda a: self.env.step(a)[0], self.probe, obs, self.horizon)
        self.probe_steps += self.horizon - 1
        self.set_representation(self.encoder(ab))
        obs, info = self.unwrapped.reset()  # the same latched start, from its first step
        return self.observation(obs), info
