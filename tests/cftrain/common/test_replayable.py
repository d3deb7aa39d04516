"""The SB3 private members an exact resume relies on are still there."""

from __future__ import annotations

from importlib.metadata import version

import gymnasium as gym
import numpy as np
from stable_baselines3 import SAC

from cftrain.common.replayable import SB3_PRIVATE


def test_sb3_still_has_every_private_member_a_resume_uses():
    env = gym.make("Pendulum-v1")
    model = SAC("MlpPolicy", env, learning_starts=1, buffer_size=10, seed=0)
    model.learn(2)  # _last_obs, _episode_num and the rest exist once learning has started
    missing = [name for name in SB3_PRIVATE if not hasattr(model, name)]
    assert not missing, (
        f"stable-baselines3 {version('stable-baselines3')} has no {', '.join(missing)}: "
        "cftrain/common/replayable.py's exact resume writes them; pin the last release that "
        "has them"
    )
    assert isinstance(model._last_obs, np.ndarray)
    assert callable(model._store_transition) and callable(model._update_current_progress_remaining)
