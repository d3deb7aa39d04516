"""A SAC agent as a :class:`cfdata.sim.policy.Policy`: the one way this toolkit runs a trained
agent, in causalcf-iter's recordings and in evaluation alike.

The agent reads the observation with the representation appended, exactly as it was trained:
nothing (variants without a representation), the constant U (``--rep-mode constant``), or U
inferred per episode (``--rep-mode probe-privileged``) from a probe of the episode's start by the
pretrained actor (privileged: the probe rewinds the simulator to the episode's start).
"""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import dataclass, field

import numpy as np

from cfdata.sim.control import TorqueHook, controller
from cfdata.sim.policy import Policy, Step
from cfdata.sim.rollout import window
from cftrain.common.adjustments import ResidualTorque
from cftrain.common.episode_reps import EpisodeRep
from cftrain.common.residual_forms import RESIDUAL_FORMS, TORQUE_MARGIN

#: ``encoder(window (T, D)) -> U (R,)``.
Encoder = Callable[[np.ndarray], np.ndarray]


class EpisodeEncoder:
    """U of an episode: ``probe`` acts ``horizon - 1`` steps from its first observation and the
    encoder turns that window (T, D) into U (R,)."""

    def __init__(self, encoder: Encoder, horizon: int, probe: Policy) -> None:
        self.encoder = encoder
        self.horizon = horizon
        self.probe = probe

    def __call__(self, first_obs: np.ndarray, step: Step) -> np.ndarray:
        ab = window(step, self.probe, first_obs, self.horizon)
        return np.asarray(self.encoder(ab), dtype=np.float32)


@dataclass(frozen=True)
class Residual:
    """The residual warm start over ``base``, in one of three forms:

    - ``substep`` (the default): the base's own action is sent and ``hook``
      (:class:`cftrain.common.adjustments.ResidualTorque`) adds ``alpha r`` caps to the
      controller's clipped torque at every simulation sub-step: at r = 0 the episode is the
      base's bit for bit; where the base saturates a joint, r of the other sign lowers its torque
      at once (no margin, no dead zone).
    - ``target``: ``clip(base(o) + alpha r, -1, 1)``, the joint targets moved. The pretrained
      actors command targets far beyond the controller's saturation error, so this moves almost
      no torque (``benchmarks/manipulation_check.py``: about 1% of joint-steps at alpha 0.3).
    - ``torque`` (the earlier form): r acts on the torque once a step, through the joint
      target: the base's joint error
      held to :data:`TORQUE_MARGIN` saturation errors, then ``alpha r`` saturation errors added
      (:meth:`cfdata.sim.control.Controller.capped`), so the controller asks
      ``clip(tau_base, +-2 cap) + alpha r cap`` of the motors, clipped to the cap. Where the
      actor saturates, r in [-1, 1] at alpha 3 spans the whole range of torque; at r = 0 the
      torque is the actor's on the step's first sub-step, and on its others while no joint moves
      by more than a saturation error (0.036 rad) within the step.

    ``control`` is CausalWorld's controller (read once per process when not given)."""

    base: Policy
    alpha: float
    form: str = "target"
    control: object = field(default=None, repr=False, compare=False)

    def __post_init__(self) -> None:
        if self.form not in RESIDUAL_FORMS:
            raise ValueError(f"unknown residual form {self.form!r}; known: {RESIDUAL_FORMS}")
        if self.form == "torque" and self.control is None:
            object.__setattr__(self, "control", controller())
        hook = ResidualTorque(self.alpha) if self.form == "substep" else None
        object.__setattr__(self, "_hook", hook)

    @property
    def hook(self) -> TorqueHook | None:
        """The ``substep`` form's hook, holding the last r (None in the other forms)."""
        return self._hook

    def combine(self, obs: np.ndarray, action: np.ndarray) -> np.ndarray:
        """obs (D,), the agent's action r (9,) -> the action sent (9,) float32 (in the
        ``substep`` form the base's, r handed to :attr:`hook`)."""
        a = self.base.act(obs)
        if self.form == "substep":
            self._hook.r = np.clip(np.asarray(action, np.float64), -1.0, 1.0)
            return a
        if self.form == "torque":
            return self.control.capped(a, obs, TORQUE_MARGIN, self.alpha * np.asarray(action))
        return np.clip(a + self.alpha * action, -1.0, 1.0).astype(np.float32)


@dataclass
class RandomResidual:
    """A residual agent (:class:`Residual`, of ``form``) with a random agent: r uniform in
    [-1, 1]^9 from its own seeded generator (what the manipulation check measures a form's
    authority with)."""

    base: Policy
    alpha: float = 0.3
    seed: int = 0
    form: str = "target"

    def __post_init__(self) -> None:
        self.residual = Residual(self.base, self.alpha, self.form)
        self.rng = np.random.default_rng(self.seed)
        suffix = "" if self.form == "target" else f" ({self.form})"
        self.name = f"random-residual={self.alpha:g}{suffix}"

    @property
    def reference(self) -> Policy:
        return self.base

    @property
    def hook(self) -> TorqueHook | None:
        return self.residual.hook

    def act(self, obs: np.ndarray) -> np.ndarray:
        return self.residual.combine(obs, self.rng.uniform(-1, 1, 9).astype(np.float32))


class AgentPolicy:
    """``act(obs (D,)) -> action``: the SB3 model on ``[obs, rep]``, as it was trained.

    ``rep`` (R,) or empty: a fixed vector (the constant U). ``episodes`` (an
    :class:`EpisodeEncoder`): an episodic policy that probes at every episode start, restarts the
    episode and acts with that episode's U (privileged). ``episode_rep`` (an
    :mod:`cftrain.common.episode_reps` object): the vector it gives at each observation, after
    :meth:`begin` at every episode start. ``residual``: the agent is a residual over a base actor.
    """

    name = "sac-agent"

    def __init__(
        self,
        model,
        rep: np.ndarray | None = None,
        episodes: EpisodeEncoder | None = None,
        *,
        episode_rep: EpisodeRep | None = None,
        residual: Residual | None = None,
    ) -> None:
        self.model = model
        self.rep = np.zeros(0, np.float32) if rep is None else np.asarray(rep, np.float32)
        self.episodes = episodes
        self.episode_rep = episode_rep
        self.residual = residual
        self._pending: np.ndarray | None = None  # the vector of the episode's first observation
        self._started = False

    def begin(self, obs: np.ndarray, info: dict) -> None:
        """An episode starts at ``obs``; ``info["confounders"]`` for an oracle."""
        if self.episode_rep is not None:
            self._pending = self.episode_rep.reset(np.asarray(obs, np.float32), info)
            self._started = True

    def _extra(self, obs: np.ndarray) -> np.ndarray:
        if self.episode_rep is None:
            return self.rep
        if not self._started:
            raise RuntimeError("begin() must be called at every episode start")
        if self._pending is not None:
            extra, self._pending = self._pending, None
            return extra
        return self.episode_rep.step(obs, {})

    @property
    def reference(self) -> Policy | None:
        """The unadjusted actor a residual agent acts on (None otherwise): what the
        manipulation check compares its applied torque with (:mod:`cftrain.common.manipulation`)."""
        return self.residual.base if self.residual else None

    @property
    def hook(self) -> TorqueHook | None:
        """A ``substep`` residual's hook (None otherwise): the rollout installs it."""
        return self.residual.hook if self.residual else None

    def act(self, obs: np.ndarray) -> np.ndarray:
        obs = np.asarray(obs, dtype=np.float32)
        x = np.concatenate([obs, self._extra(obs)])
        action = np.asarray(self.model.predict(x, deterministic=True)[0], dtype=np.float32)
        return self.residual.combine(obs, action) if self.residual else action

    def start_episode(
        self, first_obs: np.ndarray, step: Step, restart: Callable[[], np.ndarray]
    ) -> np.ndarray:
        """Probe mode: probe with ``step``, set this episode's U, ``restart()``. With an
        episode representation: :meth:`begin`. Otherwise nothing to do."""
        if self.episode_rep is not None:
            self.begin(first_obs, {})
        if self.episodes is None:
            return first_obs
        self.rep = self.episodes(first_obs, step)
        return restart()
