"""cfdata: record CausalWorld rollouts and interventions into MCAP and read them back.

The public names are imported lazily: ``import cfdata`` costs nothing, and reading a recording
never imports the simulator.
"""

from __future__ import annotations

import importlib
from typing import TYPE_CHECKING

_EXPORTS = {
    "LAYOUT": "cfdata.layout",
    "CfdataError": "cfdata.errors",
    "RecordingError": "cfdata.errors",
    "Intervention": "cfdata.interventions",
    "InterventionEvent": "cfdata.interventions",
    "Policy": "cfdata.policy",
    "RecordConfig": "cfdata.config",
    "WorldSpec": "cfdata.world",
    "record": "cfdata.recorder",
    "Scope": "cfdata.interventions",
    "Space": "cfdata.interventions",
    "Target": "cfdata.interventions",
    "Recording": "cfdata.reader",
    "Dataset": "cfdata.dataset",
    "open_recording": "cfdata.reader",
    "open_dataset": "cfdata.manifest",
    "Episode": "cfdata.records",
    "Role": "cfdata.records",
    "Triplet": "cfdata.records",
    "TripletLink": "cfdata.records",
}
__all__ = [
    "CfdataError",
    "Dataset",
    "Episode",
    "Intervention",
    "InterventionEvent",
    "LAYOUT",
    "Policy",
    "RecordConfig",
    "Recording",
    "RecordingError",
    "Role",
    "Scope",
    "Space",
    "Target",
    "Triplet",
    "TripletLink",
    "WorldSpec",
    "open_dataset",
    "open_recording",
    "record",
]

if TYPE_CHECKING:
    from cfdata.config import RecordConfig
    from cfdata.dataset import Dataset
    from cfdata.errors import CfdataError, RecordingError
    from cfdata.interventions import Intervention, InterventionEvent, Scope, Space, Target
    from cfdata.layout import LAYOUT
    from cfdata.manifest import open_dataset
    from cfdata.policy import Policy
    from cfdata.reader import Recording, open_recording
    from cfdata.recorder import record
    from cfdata.records import Episode, Role, Triplet, TripletLink
    from cfdata.world import WorldSpec


def __getattr__(name: str):
    if name in _EXPORTS:
        return getattr(importlib.import_module(_EXPORTS[name]), name)
    raise AttributeError(f"module 'cfdata' has no attribute {name!r}")


def __dir__() -> list[str]:
    return sorted({*globals(), *__all__})
