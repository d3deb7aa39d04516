"""A SAC agent as a :class:`cfdata.policy.Policy`: the one way this toolkit runs a trained
agent, in causalcf-iter's recordings and in evaluation alike.

The agent reads the observation with the representation appended, exactly as it was trained:
nothing (variants without a representation), the constant U (``--rep-mode constant``), or U
inferred per episode (``--rep-mode episode``) from a probe of the episode's start by the
pretrained actor (privileged: the probe rewinds the simulator to the episode's start).
"""

from __future__ import annotations

from collections.abc import Callable

import numpy as np

from cfdata.policy import Policy, Step
from cfdata.rollout import window

#: ``encoder(window (T, D)) -> U (R,)``.
Encoder = Callable[[np.ndarray], np.ndarray]


class EpisodeEncoder:
    """U of an episode: ``probe`` acts ``horizon - 1`` steps from its first observation and the
    encoder turns that window (T, D) into U (R,)."""

    def __init__(self, encoder: Encoder, horizon: int, probe: Policy) -> None:
        self.encoder, self.horizon, self.probe = encoder, horizon, probe

    def __call__(self, first_obs: np.ndarray, step: Step) -> np.ndarray:
        ab = window(step, self.probe, first_obs, self.horizon)
        return np.asarray(self.encoder(ab), dtype=np.float32)


class AgentPolicy:
    """``act(obs (D,)) -> action``: the SB3 model on ``[obs, rep]`` (rep (R,) or empty).

    With ``episodes`` (an :class:`EpisodeEncoder`) it is an episodic policy: at every episode
    start it probes, restarts the episode and acts with that episode's U.
    """

    name = "sac-agent"

    def __init__(
        self, model, rep: np.ndarray | None = None, episodes: EpisodeEncoder | None = None
    ) -> None:
        self.model = model
        self.rep = np.zeros(0, np.float32) if rep is None else np.asarray(rep, np.float32)
        self.episodes = episodes

    def act(self, obs: np.ndarray) -> np.ndarray:
        x = np.concatenate([np.asarray(obs, dtype=np.float32), self.rep])
        return np.asarray(self.model.predict(x, deterministic=True)[0], dtype=np.float32)

    def start_episode(
        self, first_obs: np.ndarray, step: Step, restart: Callable[[], np.ndarray]
    ) -> np.ndarray:
        """Episode mode: probe with ``step``, set this episode's U, ``restart()``; otherwise
        nothing to do."""
        if self.episodes is None:
            return first_obs
        self.rep = self.episodes(first_obs, step)
        return restart()
