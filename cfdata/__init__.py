"""cfdata: record CausalWorld rollouts and interventions into MCAP and read them back.

The public names are imported lazily: ``import cfdata`` costs nothing, and reading a recording
never imports the simulator.
"""

from __future__ import annotations

import importlib
from typing import TYPE_CHECKING

_EXPORTS = {
    "LAYOUT": "cfdata.data.layout",
    "ObservationLayout": "cfdata.data.layout",
    "layout_for": "cfdata.data.task_layouts",
    "CfdataError": "cfdata.base.errors",
    "RecordingError": "cfdata.base.errors",
    "Intervention": "cfdata.data.interventions",
    "InterventionEvent": "cfdata.data.interventions",
    "Policy": "cfdata.sim.policy",
    "RecordConfig": "cfdata.recording.config",
    "WorldSpec": "cfdata.sim.world",
    "record": "cfdata.recording.recorder",
    "Scope": "cfdata.data.interventions",
    "Space": "cfdata.data.interventions",
    "Target": "cfdata.data.interventions",
    "Recording": "cfdata.format.reader",
    "Dataset": "cfdata.datasets.dataset",
    "open_recording": "cfdata.format.reader",
    "open_dataset": "cfdata.datasets.sources",
    "Episode": "cfdata.data.records",
    "Role": "cfdata.data.records",
    "Triplet": "cfdata.data.records",
    "TripletLink": "cfdata.data.records",
}
__all__ = [
    "CfdataError",
    "Dataset",
    "Episode",
    "Intervention",
    "InterventionEvent",
    "LAYOUT",
    "ObservationLayout",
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
    "layout_for",
    "open_dataset",
    "open_recording",
    "record",
]

if TYPE_CHECKING:
    from cfdata.base.errors import CfdataError, RecordingError
    from cfdata.data.interventions import Intervention, InterventionEvent, Scope, Space, Target
    from cfdata.data.layout import LAYOUT, ObservationLayout
    from cfdata.data.records import Episode, Role, Triplet, TripletLink
    from cfdata.data.task_layouts import layout_for
    from cfdata.datasets.dataset import Dataset
    from cfdata.datasets.sources import open_dataset
    from cfdata.format.reader import Recording, open_recording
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
