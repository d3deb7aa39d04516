"""Gymnasium wrappers that give SAC its task variant and its causal representation.

Nothing in CausalWorld is edited: the representation is appended by an observation wrapper,
the goal curriculum is a reset wrapper over :class:`cfdata.sim.env.CausalWorldEnv`.
"""

from __future__ import annotations

import gymnasium as gym
import numpy as np

from cfdata.base.errors import ConfigError
from cfdata.data.interventions import Space, Target
from cfdata.data.layout import LAYOUT
from cfdata.sim.policy import Policy
from cfdata.sim.ranges import ConfounderRange
from cftrain.common.agent import EpisodeEncoder, Residual
from cftrain.common.episode_reps import EpisodeRep


class NewGoalEveryReset(gym.Wrapper):
    """A new goal drawn from ``space`` with the environment's own generator at every reset (the
    reference's "goal intervention every reset"; every goal of a task with several: reaching's
    three fingertip goals), latched into the episode's start beside the interventions an outer
    wrapper passes in ``options``."""

    def __init__(self, env: gym.Env, space: Space = Space.A) -> None:
        super().__init__(env)
        self.space = space

    def reset(self, *, seed: int | None = None, options: dict | None = None):
        if seed is not None:  # seed the generator before drawing from it
            self.unwrapped.rng = np.random.default_rng(seed)
        env = self.unwrapped
        goals = [
            env.sample(Target.GOAL_POSE, self.space, obj=o) for o in env.objects(Target.GOAL_POSE)
        ]
        given = list((options or {}).get("interventions", []))
        return self.env.reset(options={**(options or {}), "interventions": [*given, *goals]})


class LatchedConfounders(gym.Wrapper):
    """Confounders drawn per episode from their ranges (seeded, the environment's generator),
    latched into its start; ``info["confounders"]`` holds the values the simulator applied (read
    from pybullet itself; a value CausalWorld stores but pybullet does not hold is refused).

    ``exclude(values) -> bool`` redraws a combination never to be trained on (a held-out
    corner), at most 1000 times.
    """

    def __init__(self, env: gym.Env, ranges: tuple[ConfounderRange, ...], exclude=None) -> None:
        super().__init__(env)
        self.ranges = ranges
        self.exclude = exclude
        self.values: dict[str, tuple[float, ...]] = {}

    def reset(self, *, seed: int | None = None, options: dict | None = None):
        if seed is not None:
            self.unwrapped.rng = np.random.default_rng(seed)
        env = self.unwrapped
        for _ in range(1000):  # each object's where the task has several (stacking2's blocks)
            drawn = [
                env.sample(r.target, Space.RANGE, obj=o)
                for r in self.ranges
                for o in env.objects(r.target)
            ]
            self.values = {iv.label: iv.value for iv in drawn}
            if self.exclude is None or not self.exclude(self.values):
                break
        given = list((options or {}).get("interventions", []))
        obs, info = self.env.reset(options={**(options or {}), "interventions": [*drawn, *given]})
        applied = {iv.label: env.applied_value(iv.target, iv.obj) for iv in drawn}
        return obs, {**info, "confounders": applied}


class ResidualAction(gym.Wrapper):
    """A residual policy over a base actor: the agent's action r in [-1, 1]^9 acts as
    :class:`cftrain.common.agent.Residual` of ``form`` says (``substep``: ``alpha r`` caps added
    to the controller's clipped torque at every sub-step of this step, through the hook the
    wrapper installs in the world for the step alone; ``torque``: the earlier once-a-step form;
    ``target``: ``clip(base(o) + alpha * r, -1, 1)``), with ``o`` the observation's first
    ``layout.dim`` values (the raw observation of the task, whatever representation an inner
    wrapper appended).

    With r = 0 the episode is the base actor's (bit for bit in the ``substep`` and ``target``
    forms; in the earlier ``torque`` form its torque on each step's first sub-step only): the
    warm start that lets SAC learn within a CPU budget (the agent's mean action starts at zero,
    :func:`cftrain.training.sac.new_sac`).
    """

    def __init__(self, env: gym.Env, base: Policy, alpha: float, form: str = "substep") -> None:
        super().__init__(env)
        self.residual = Residual(base, float(alpha), form)
        self.dim = getattr(env.unwrapped, "layout", LAYOUT).dim
        self._obs: np.ndarray | None = None

    def reset(self, **kwargs):
        obs, info = self.env.reset(**kwargs)
        self._obs = obs
        return obs, info

    def step(self, action: np.ndarray):
        sent = self.combine(self._obs, action)
        world = self.env.unwrapped
        world.torque_hook = self.residual.hook
        try:
            out = self.env.step(sent)
        finally:
            world.torque_hook = None
        self._obs = out[0]
        return out

    def combine(self, obs: np.ndarray, action: np.ndarray) -> np.ndarray:
        raw = np.asarray(obs[: self.dim], np.float32)
        return self.residual.combine(raw, np.asarray(action, np.float32))


class AppendRepresentation(gym.Wrapper):
    """Appends what an episode representation (:mod:`cftrain.common.episode_reps`) gives at each
    observation: (D,) -> (D + width,) float32."""

    def __init__(self, env: gym.Env, rep: EpisodeRep) -> None:
        super().__init__(env)
        self.rep = rep
        dim = env.observation_space.shape[0] + rep.width
        self.observation_space = gym.spaces.Box(-np.inf, np.inf, (dim,), np.float32)

    def reset(self, **kwargs):
        obs, info = self.env.reset(**kwargs)
        return np.concatenate([obs, self.rep.reset(obs, info)]).astype(np.float32), info

    def step(self, action: np.ndarray):
        obs, reward, terminated, truncated, info = self.env.step(action)
        extra = self.rep.step(obs, info)
        return np.concatenate([obs, extra]).astype(np.float32), reward, terminated, truncated, info

    def update(self, representation) -> None:
        """A refitted CF model: its encoder from now on (an online U already shown stays)."""
        self.rep.set_encoder(representation.infer)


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

    def __init__(self, env, encoder, horizon: int, probe: Policy, initial: np.ndarray) -> None:
        super().__init__(env, initial)
        self.episodes = EpisodeEncoder(encoder, horizon, probe)
        self.probe_steps = 0

    def update(self, representation) -> None:
        """A refitted CF model: its encoder from the next episode on (this episode keeps its U,
        the one the agent has been acting with)."""
        self.episodes.encoder = representation.infer

    def reset(self, *, seed: int | None = None, options: dict | None = None):
        obs, _ = self.env.reset(seed=seed, options=options)
        self.set_representation(self.episodes(obs, lambda a: self.env.step(a)[0]))
        self.probe_steps += self.episodes.horizon - 1
        obs, info = self.unwrapped.reset()  # the same latched start, from its first step
        return self.observation(obs), info
