"""stable-baselines3 for this package, imported after gym is imported quietly: SB3 probes for gym,
whose import prints a banner."""

from cfdata.sim.world import import_gym_quietly

import_gym_quietly()

from stable_baselines3 import SAC  # noqa: E402
from stable_baselines3.common.callbacks import BaseCallback, CallbackList  # noqa: E402
from stable_baselines3.common.logger import Logger  # noqa: E402
from stable_baselines3.common.monitor import Monitor  # noqa: E402
from stable_baselines3.common.utils import configure_logger  # noqa: E402

__all__ = ["SAC", "BaseCallback", "CallbackList", "Logger", "Monitor", "configure_logger"]
