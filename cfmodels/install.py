"""cfmodels' own needs in the install-hint table of :mod:`cfdata.base.install`."""

from __future__ import annotations

from cfdata.base.install import register

PACKAGES = {"torch": "torch==2.13.0", "matplotlib": "matplotlib", "tensorboard": "tensorboard"}
EXTRAS = {"torch": "models", "matplotlib": "models", "tensorboard": "tensorboard"}
register(PACKAGES, EXTRAS)
