"""cftrain's own needs in the install-hint table of :mod:`cfdata.base.install` (with cfmodels',
which it builds on)."""

from __future__ import annotations

import cfmodels.install  # noqa: F401  (registers torch and matplotlib)
from cfdata.base.install import register

PACKAGES = {"stable_baselines3": "stable-baselines3"}
EXTRAS = {"stable_baselines3": "train"}
register(PACKAGES, EXTRAS)
