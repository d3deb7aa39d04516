"""Reading cfdata recordings back as episodes and (AB, C, D) triplets.

A finished file is read through its index: only the per-episode EpisodeBlock attachments and the
metadata records are touched, never the per-step messages. A file whose writer died (no summary)
is scanned linearly; every complete episode before the tear is returned and the recording says
it is incomplete.
"""

from __future__ import annotations

import struct
from collections import Counter
from collections.abc import Iterator
from dataclasses import dataclass, field
from functools import cached_property
from pathlib import Path

import numpy as np
from mcap.exceptions import McapError
from mcap.reader import make_reader
from mcap.records import Attachment, Metadata

from cfdata.base.errors import (
    ConfigError,
    CorruptRecordingError,
    ItemNotFoundError,
    RecordingNotFoundError,
    SchemaVersionError,
)
from cfdata.data.layout import ObservationLayout
from cfdata.data.records import Episode, Triplet, TripletLink
from cfdata.format import bounded, codec, schema
from cfdata.format.bounded import BoundedReader, open_bounded
from cfdata.format.header import RecordingHeader
from cfdata.format.integrity import attachment_ok

_MAGIC = b"\x89MCAP0\r\n"


@dataclass
class _Scan:
    metadata: dict[str, dict[str, str]] = field(default_factory=dict)
    blocks: list[bytes] = field(default_factory=list)
    indexed: bool = False
    torn: bool = False


def _check_attachment_crcs(f: BoundedReader, summary) -> None:
    """Every attachment (the episode blocks) matches its CRC before its bytes are used."""
    for index in summary.attachment_indexes:
        f.seek(index.offset)
        if not attachment_ok(f.read(index.length)):
            raise ValueError(f"attachment {index.name} fails its CRC")


def _scan(path: Path) -> _Scan:
    out = _Scan()
    with open_bounded(path) as f:
        try:
            reader = make_reader(f)
            summary = reader.get_summary()
        except Exception:  # truncated footer, bad magic: fall back to a linear scan
            summary = None
        if summary is not None:
            out.indexed = True
            try:
                _check_attachment_crcs(f, summary)
                for m in reader.iter_metadata():
                    out.metadata[m.name] = dict(m.metadata)
                for a in reader.iter_attachments():
                    if a.name.startswith(schema.EPISODE_ATTACHMENT_PREFIX):
                        out.blocks.append(a.data)
            except (CorruptRecordingError, McapError, ValueError, OSError, EOFError) as exc:
                raise CorruptRecordingError(f"{path}: corrupt MCAP index ({exc})") from None
            return out
        f.seek(0)
        try:
            for record in bounded.records(f, chunks=False):  # they hold no blocks
                if isinstance(record, Metadata):
                    out.metadata[record.name] = dict(record.metadata)
                elif isinstance(record, Attachment) and record.name.startswith(
                    schema.EPISODE_ATTACHMENT_PREFIX
                ):
                    out.blocks.append(record.data)
        except (
            CorruptRecordingError,  # a length beyond the file: a tear
            McapError,
            ValueError,
            EOFError,
            OSError,
            AssertionError,
            struct.error,
        ):
            out.torn = True  # the tear: everything before it was read
    return out


class Recording:
    """One cfdata MCAP file.

    Example:
        >>> import pathlib, tempfile
        >>> from cfdata import RecordConfig, record
        >>> tmp = pathlib.Path(tempfile.mkdtemp())
        >>> (cf_file,) = record(RecordConfig(count=3, horizon=8, seed=7, out=tmp / "cf.mcap"))
        >>> from cfdata.format.reader import open_recording
        >>> rec = open_recording(cf_file)
        >>> t = next(rec.triplets())
        >>> t.ab.shape, t.c.shape, t.d.shape  # (T, D), (D,), (T - 1, D)
        ((8, 56), (56,), (7, 56))
    """

    def __init__(self, path: str | Path) -> None:
        self.path = Path(path)
        if not self.path.is_file():
            raise RecordingNotFoundError(f"{self.path}: no such recording")
        with open(self.path, "rb") as f:
            if f.read(len(_MAGIC)) != _MAGIC:
                raise CorruptRecordingError(f"{self.path}: not an MCAP file")
        scan = _scan(self.path)
        if schema.RECORDING_METADATA not in scan.metadata:
            raise CorruptRecordingError(f"{self.path}: not a cfdata recording (no header)")
        metadata = scan.metadata[schema.RECORDING_METADATA]
        try:
            version = int(metadata["schema_version"])
        except (KeyError, ValueError):
            raise CorruptRecordingError(f"{self.path}: header has no schema version") from None
        if version != schema.SCHEMA_VERSION:
            raise SchemaVersionError(
                f"{self.path}: schema version {version} is not supported "
                f"(this cfdata reads version {schema.SCHEMA_VERSION}; re-record it)"
            )
        #: the typed ``cfdata.recording`` metadata (:class:`RecordingHeader`)
        self.header = RecordingHeader.from_metadata(metadata, self.path)
        self._summary = scan.metadata.get(schema.SUMMARY_METADATA)
        self._blocks = scan.blocks
        self.torn = scan.torn
        self.indexed = scan.indexed

    @property
    def complete(self) -> bool:
        """True when the writer finished normally and the file has its final name."""
        return (
            self.indexed
            and self._summary is not None
            and self._summary.get("complete") == "true"
            and not self.path.name.endswith(schema.PARTIAL_SUFFIX)
        )

    @property
    def task(self) -> str:
        return self.header.task

    @property
    def mode(self) -> str:
        return self.header.mode

    @property
    def layout(self) -> ObservationLayout:
        """The observation layout this recording was written with (its layout record)."""
        return self.header.layout

    @cached_property
    def _decoded(self) -> tuple[dict[int, Episode], list[TripletLink]]:
        episodes: dict[int, Episode] = {}
        links: list[TripletLink] = []
        for data in self._blocks:
            try:
                ep, ls = codec.episode_from_block(data)
            except Exception as exc:  # a damaged block in an otherwise readable file
                raise CorruptRecordingError(f"{self.path}: corrupt episode block ({exc})") from None
            episodes[ep.episode] = ep
            links.extend(ls)
        return episodes, links

    def episodes(self) -> Iterator[Episode]:
        """Every complete episode, in recording order."""
        yield from self._decoded[0].values()

    def episode(self, index: int) -> Episode:
        """The complete episode numbered ``index``; a number it does not hold is an
        :class:`~cfdata.base.errors.ItemNotFoundError` that says which it holds."""
        episodes = self._decoded[0]
        if index not in episodes:
            held = f"{min(episodes)}-{max(episodes)}" if episodes else "none"
            raise ItemNotFoundError(
                f"{self.path.name} has no complete episode {index} (it holds {len(episodes)}: "
                f"{held})"
            )
        return episodes[index]

    def triplet_links(self) -> list[TripletLink]:
        return list(self._decoded[1])

    def complete_links(self) -> list[TripletLink]:
        """The links of the triplets whose episodes are both complete (what :meth:`triplets`
        yields, in order)."""
        episodes, links = self._decoded
        return [
            link
            for link in links
            if link.factual_episode in episodes and link.counterfactual_episode in episodes
        ]

    def triplets(self) -> Iterator[Triplet]:
        """Every triplet whose episodes are both complete."""
        for link in self.complete_links():
            yield self.triplet_of(link)

    def triplet_of(self, link: TripletLink) -> Triplet:
        """The triplet a link of :meth:`complete_links` points at."""
        episodes = self._decoded[0]
        fact = episodes[link.factual_episode]
        cf = episodes[link.counterfactual_episode]
        ab = fact.observations[link.ab_start : link.ab_start + link.ab_length]
        d = cf.observations[link.c_index + 1 : link.c_index + 1 + link.d_length]
        k = link.intervention_event
        event = cf.interventions[k] if 0 <= k < len(cf.interventions) else None
        # C is the intervened start (row c_index), or what a mid-episode intervention produced.
        c = cf.observations[link.c_index]
        if event is not None and event.observation is not None:
            c = np.asarray(event.observation, dtype=np.float32)
        return Triplet(
            index=link.index,
            seed=link.seed,
            ab=ab,
            c=c,
            d=d,
            intervention=event,
            confounders=link.confounders,
            factual_episode=link.factual_episode,
            counterfactual_episode=link.counterfactual_episode,
        )

    def summary(self) -> dict:
        """Counts and identity of the recording (what ``cfdata info --json`` prints)."""
        episodes = list(self.episodes())
        per_target = Counter(e.intervention.label for ep in episodes for e in ep.interventions)
        return {
            "path": str(self.path),
            "schema_version": self.header.schema_version,
            "task": self.task,
            "mode": self.mode,
            "episodes": len(episodes),
            "triplets": sum(1 for _ in self.triplets()),
            "steps": sum(len(ep) for ep in episodes),
            "interventions": dict(sorted(per_target.items())),
            "complete": self.complete,
        }


def open_recording(path: str | Path) -> Recording:
    """Open a cfdata recording (finished, or partial after a crash)."""
    return Recording(path)


def open_complete(path: str | Path, allow_incomplete: bool = False) -> Recording:
    """:func:`open_recording`, refusing a recording whose writer did not finish unless
    ``allow_incomplete`` (then its complete episodes are read)."""
    rec = open_recording(path)
    if not rec.complete and not allow_incomplete:
        raise ConfigError(
            f"{rec.path} is incomplete (its writer did not finish): recover it with "
            "`cfdata recover`, or pass --allow-incomplete to read its complete episodes"
        )
    return rec
