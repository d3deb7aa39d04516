"""cfdata: record CausalWorld rollouts and interventions into MCAP and read them back.

The public names are imported lazily, so that ``cfdata._entry`` can check the dependencies
before anything heavy is imported.
"""

from __future__ import annotations

import importlib
from typing import TYPE_CHECKING

_EXPORTS = {
    "LAYOUT": "cfdata.layout",
    "CfdataError": "cfdata.errors",
    "RecordingError": "cfdata.errors",
    "Intervention": "cfdata.interventions",
    "Scope": "cfdata.interventions",
    "Space": "cfdata.interventions",
    "Target": "cfdata.interventions",
    "Recording": "cfdata.reader",
    "open_recording": "cfdata.reader",
    "Episode": "cfdata.records",
    "Role": "cfdata.records",
    "Triplet": "cfdata.records",
}
__all__ = [
    "LAYOUT",
    "CfdataError",
    "Episode",
    "Intervention",
    "Recording",
    "RecordingError",
    "Role",
    "Scope",
    "Space",
    "Target",
    "Triplet",
    "open_recording",
]

if TYPE_CHECKING:
    from cfdata.errors import CfdataError, RecordingError
    from cfdata.interventions import Intervention, Scope, Space, Target
    from cfdata.layout import LAYOUT
    from cfdata.reader import Recording, open_recording
    from cfdata.records import Episode, Role, Triplet


def __getattr__(name: str):
    if name in _EXPORTS:
        return getattr(importlib.import_module(_EXPORTS[name]), name)
    raise AttributeError(f"module 'cfdata' has no attribute {name!r}")
