"""The recording header: the file-level ``cfdata.recording`` metadata record, typed.

MCAP metadata is a map of strings; this is the one place that turns it into typed values and
back. The recorder builds a :class:`RecordingHeader`, the writer stores
:meth:`RecordingHeader.to_metadata`, the reader returns :meth:`RecordingHeader.from_metadata`.
Fields an older schema-2 writer did not write are ``None`` and stay absent when written again;
keys this version does not know are kept in :attr:`RecordingHeader.extra`.

Example:
    >>> from cfdata.format.header import RecordingHeader
    >>> h = RecordingHeader(task="pushing", mode="plain", config={"seed": 0},
    ...     observation_layout={"dim": 2}, observation_low=(0.0, 0.0),
    ...     observation_high=(1.0, 1.0), observation_normalised=(True, False),
    ...     spaces={}, dt=0.004)
    >>> h.to_metadata()["observation_normalised"]
    '[true, false]'
    >>> RecordingHeader.from_metadata(h.to_metadata()) == h
    True
"""

from __future__ import annotations

import dataclasses
import json
from collections.abc import Callable, Mapping
from dataclasses import dataclass, field
from functools import cached_property
from typing import Any

from cfdata.base.errors import CorruptRecordingError
from cfdata.data.layout import ObservationLayout
from cfdata.format.schema import SCHEMA_VERSION


def _sorted_json(value: Any) -> str:
    return json.dumps(value, sort_keys=True)


def _json(value: Any) -> str:
    return json.dumps(value)


def _floats(text: str) -> tuple[float, ...]:
    return tuple(float(v) for v in json.loads(text))


def _bools(text: str) -> tuple[bool, ...]:
    return tuple(bool(v) for v in json.loads(text))


def _strings(text: str) -> tuple[str, ...]:
    return tuple(str(v) for v in json.loads(text))


def _dict(text: str) -> dict:
    value = json.loads(text)
    if not isinstance(value, dict):
        raise ValueError("not a JSON object")
    return value


#: How each field is written (value -> text) and read (text -> value). The writers are those the
#: recorder has always used, so a header read and written again is the same bytes.
_CODECS: dict[str, tuple[Callable[[Any], str], Callable[[str], Any]]] = {
    "schema_version": (str, int),
    "task": (str, str),
    "mode": (str, str),
    "config": (_sorted_json, _dict),
    "shard": (str, int),
    "shards": (str, int),
    "first_item": (str, int),
    "item_count": (str, int),
    "versions": (_sorted_json, _dict),
    "observation_layout": (_json, _dict),
    "observation_names": (lambda v: _json(list(v)), _strings),
    "observation_low": (lambda v: _sorted_json(list(v)), _floats),
    "observation_high": (lambda v: _sorted_json(list(v)), _floats),
    "observation_normalised": (lambda v: _sorted_json(list(v)), _bools),
    "action_dim": (str, int),
    "dt": (repr, float),
    "spaces": (_sorted_json, _dict),
    "confounder_ranges": (lambda v: _json(list(v)), _strings),
    "start_time_ns": (str, int),
    "robot_urdf": (str, str),
    "observation_units": (_json, _dict),
    "world_frame": (str, str),
    "actions": (str, str),
    "reward": (_json, _dict),
    "licence": (str, str),
    "recovered_from": (str, str),
}


@dataclass(frozen=True)
class RecordingHeader:
    """What is needed to interpret (and redo) a recording, as the recorder wrote it."""

    task: str
    mode: str
    #: the full :class:`cfdata.recording.config.RecordConfig` as JSON
    config: dict
    #: :meth:`cfdata.data.layout.ObservationLayout.to_json` of the observation layout
    observation_layout: dict
    #: raw bounds of every observation value (D,), and which values are normalised to [-1, 1]
    observation_low: tuple[float, ...]
    observation_high: tuple[float, ...]
    observation_normalised: tuple[bool, ...]
    #: CausalWorld's intervention spaces A and B
    spaces: dict
    #: seconds per step
    dt: float
    schema_version: int = SCHEMA_VERSION
    shard: int | None = None
    shards: int | None = None
    first_item: int | None = None
    item_count: int | None = None
    versions: dict | None = None
    observation_names: tuple[str, ...] | None = None
    action_dim: int | None = None
    confounder_ranges: tuple[str, ...] | None = None
    start_time_ns: int | None = None
    robot_urdf: str | None = None
    observation_units: dict | None = None
    world_frame: str | None = None
    actions: str | None = None
    reward: dict | None = None
    licence: str | None = None
    #: the file a recovered recording was rewritten from
    recovered_from: str | None = None
    #: keys this version does not know, as written
    extra: Mapping[str, str] = field(default_factory=dict)

    @property
    def dim(self) -> int:
        """D, the number of values per observation."""
        return int(self.observation_layout["dim"])

    @cached_property
    def layout(self) -> ObservationLayout:
        """The observation layout, rebuilt from the layout record (no simulator needed)."""
        try:
            return ObservationLayout.from_json(self.observation_layout)
        except (ValueError, TypeError, KeyError) as exc:
            raise CorruptRecordingError(f"the header's observation layout: {exc}") from None

    def to_metadata(self) -> dict[str, str]:
        """The MCAP metadata map (absent fields left out, unknown keys kept)."""
        out = {
            name: dump(getattr(self, name))
            for name, (dump, _) in _CODECS.items()
            if getattr(self, name) is not None
        }
        return out | dict(self.extra)

    @classmethod
    def from_metadata(cls, metadata: Mapping[str, str], source: object = "") -> RecordingHeader:
        """The typed header of a metadata map; a missing or malformed field is a one-line
        :class:`CorruptRecordingError` naming ``source`` (the file)."""
        values: dict[str, Any] = {}
        for name, (_, load) in _CODECS.items():
            if name in metadata:
                try:
                    values[name] = load(metadata[name])
                except (TypeError, ValueError, KeyError):
                    raise CorruptRecordingError(
                        f"{source}: header field {name!r} cannot be read"
                    ) from None
        required = [
            f.name
            for f in dataclasses.fields(cls)
            if f.default is dataclasses.MISSING and f.default_factory is dataclasses.MISSING
        ]
        for name in required:
            if name not in values or values[name] in ("", None):
                raise CorruptRecordingError(f"{source}: header has no {name!r}")
        extra = {k: v for k, v in metadata.items() if k not in _CODECS}
        header = cls(**values, extra=extra)
        header._check(source)
        return header

    def _check(self, source: object) -> None:
        try:
            dim = self.dim
        except (KeyError, TypeError, ValueError):
            raise CorruptRecordingError(
                f"{source}: header's observation layout has no 'dim'"
            ) from None
        for name in ("observation_low", "observation_high", "observation_normalised"):
            if len(getattr(self, name)) != dim:
                raise CorruptRecordingError(f"{source}: header field {name!r} is not {dim} values")
