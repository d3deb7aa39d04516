"""cfmodels: the counterfactual (CF) model fitted from cfdata recordings.

Public calls (imported lazily, so that ``import cfmodels`` does not load torch)::

    cfmodels.fit(files, cfg, out, init=None)      # a model folder: model, metrics, U, curves
    cfmodels.CausalRepresentation.load(folder)    # U from AB windows
"""

from __future__ import annotations

import importlib
from typing import TYPE_CHECKING

_EXPORTS = {
    "fit": "cfmodels.fitting",
    "FitResult": "cfmodels.fitting",
    "FitConfig": "cfmodels.config",
    "preset": "cfmodels.config",
    "CausalRepresentation": "cfmodels.rep",
    "TripletDataset": "cfmodels.torch_dataset",
}
__all__ = [
    "CausalRepresentation",
    "FitConfig",
    "FitResult",
    "fit",
    "preset",
    "TripletDataset",
]

if TYPE_CHECKING:
    from cfmodels.config import FitConfig, preset
    from cfmodels.fitting import FitResult, fit
    from cfmodels.rep import CausalRepresentation
    from cfmodels.torch_dataset import TripletDataset


def __getattr__(name: str):
    if name in _EXPORTS:
        return getattr(importlib.import_module(_EXPORTS[name]), name)
    raise AttributeError(f"module 'cfmodels' has no attribute {name!r}")


def __dir__() -> list[str]:
    return sorted({*globals(), *__all__})
