"""cfdata: record CausalWorld rollouts and interventions into MCAP and read them back."""

from cfdata.errors import CfdataError, RecordingError
from cfdata.interventions import Intervention, Scope, Space, Target
from cfdata.layout import LAYOUT
from cfdata.reader import Recording, open_recording
from cfdata.records import Episode, Role, Triplet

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
