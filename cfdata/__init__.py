"""cfdata: record CausalWorld rollouts and interventions into MCAP and read them back.

The public names are imported lazily: ``import cfdata`` costs nothing, and reading a recording
never imports the simulator.
"""

from __future__ import annotations

import importlib
from typing import TYPE_CHECKING

_EXPORTS = {
    "LAYOUT": "cfdata.format.layout",
    "CfdataError": "cfdata.base.errors",
    "RecordingError": "cfdata.base.errors",
    "Intervention": "cfdata.format.interventions",
    "InterventionEvent": "cfdata.format.interventions",
    "Policy": "cfdata.sim.policy",
    "RecordConfig": "cfdata.recording.config",
    "WorldSpec": "cfdata.sim.world",
    "record": "cfdata.recording.recorder",
    "Scope": "cfdata.format.interventions",
    "Space": "cfdata.format.interventions",
    "Target": "cfdata.format.interventions",
    "Recording": "cfdata.format.reader",
    "Dataset": "cfdata.format.dataset",
    "open_recording": "cfdata.format.reader",
    "open_dataset": "cfdata.format.manifest",
    "Episode": "cfdata.format.records",
    "Role": "cfdata.format.records",
    "Triplet": "cfdata.format.records",
    "TripletLink": "cfdata.format.records",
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
    from cfdata.base.errors import CfdataError, RecordingError
    from cfdata.format.dataset import Dataset
    from cfdata.format.interventions import Intervention, InterventionEvent, Scope, Space, Target
    from cfdata.format.layout import LAYOUT
    from cfdata.format.manifest import open_dataset
    from cfdata.format.reader import Recording, open_recording
    from cfdata.format.records import Episode, Role, Triplet, TripletLink
    from cfdata.recording.config import RecordConfig
    from cfdata.recording.recorder import record
    from cfdata.sim.policy import Policy
    from cfdata.sim.world import WorldSpec


def __getattr__(name: str):
    if name in _EXPORTS:
        return getattr(importlib.import_module(_EXPORTS[name]), name)
    raise AttributeError(f"module 'cfdata' has no attribute {name!r}")


def __dir__() -> list[str]:
    return sorted({*globals(), *__all__})
