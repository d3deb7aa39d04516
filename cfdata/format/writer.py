"""Crash-safe MCAP writer for cfdata recordings.

The file is written as ``NAME.mcap.partial`` and renamed to ``NAME.mcap`` when finished. Each
episode is written whole when it ends: its messages, whose chunk is then closed, then its
EpisodeBlock attachment, and the stream is flushed. A crash loses at most the episode in
progress, for this package's reader and for any generic MCAP reader alike.
"""

from __future__ import annotations

import os
from collections.abc import Callable, Sequence
from pathlib import Path
from types import TracebackType

import numpy as np
from foxglove_schemas_protobuf.FrameTransforms_pb2 import FrameTransforms
from foxglove_schemas_protobuf.JointStates_pb2 import JointStates
from foxglove_schemas_protobuf.SceneUpdate_pb2 import SceneUpdate
from google.protobuf.message import Message
from mcap.writer import CompressionType, Writer
from mcap_protobuf.schema import build_file_descriptor_set

from cfdata.base.atomic import partial_path
from cfdata.base.errors import OutputError
from cfdata.data.records import Episode, TripletLink
from cfdata.format import codec, schema
from cfdata.format.denormalise import Denormaliser
from cfdata.format.header import RecordingHeader
from cfdata.format.scene_channels import STRING_SCHEMA, SceneChannels

_NS = 1_000_000_000
_CHUNK_SIZE = 1 << 20


def _step_setter(dim: int) -> Callable[[Message], Callable[[Sequence], None]]:
    """setter(msg)(row) of a step after the first: episode, index, time, reward, fractional
    success, then the ``dim`` values of the observation and those of the action."""

    def setter(msg: Message) -> Callable[[Sequence], None]:
        def set_row(row: Sequence) -> None:
            msg.episode, msg.index, msg.time, msg.reward, msg.fractional_success = row[:5]
            msg.observation[:] = row[5 : 5 + dim]
            msg.action[:] = row[5 + dim :]

        return set_row

    return setter


class RecordingWriter:
    """Writes episodes and triplets of one recording.

    Example:
        >>> import pathlib, tempfile
        >>> from cfdata import RecordConfig, record
        >>> tmp = pathlib.Path(tempfile.mkdtemp())
        >>> (cf_file,) = record(RecordConfig(count=3, horizon=8, seed=7, out=tmp / "cf.mcap"))
        >>> from cfdata.format.denormalise import Denormaliser
        >>> from cfdata.format.reader import open_recording
        >>> from cfdata.format.writer import RecordingWriter
        >>> src = open_recording(cf_file)
        >>> with RecordingWriter(tmp / "copy.mcap", src.header,
        ...                      Denormaliser.from_header(src.header)) as w:
        ...     for ep in src.episodes():
        ...         w.write_episode(ep)
        ...
        >>> w.counts["episodes"], open_recording(tmp / "copy.mcap").complete
        (6, True)
    """

    def __init__(
        self,
        path: str | Path,
        header: RecordingHeader,
        denormaliser: Denormaliser,
        partial: Path | None = None,
    ) -> None:
        self.path = Path(path)
        #: The name written to until the file is finished (``NAME.mcap.partial`` by default).
        self.partial = Path(partial) if partial is not None else partial_path(self.path)
        try:
            self.partial.parent.mkdir(parents=True, exist_ok=True)
            self._stream = open(self.partial, "xb" if partial else "wb")  # noqa: SIM115
        except OSError as exc:
            raise OutputError(f"cannot write {self.partial}: {exc.strerror}") from None
        self._denorm = denormaliser
        # zstd chunks, every index, the summary; DataEnd holds the whole data section's CRC
        self._w = Writer(
            self._stream,
            chunk_size=_CHUNK_SIZE,
            compression=CompressionType.ZSTD,
            enable_data_crcs=True,
        )
        self._w.start(profile=schema.PROFILE, library="cfdata")
        self._channels: dict[str, int] = {}
        for topic, cls in schema.TOPIC_MESSAGES.items():
            self._register(topic, cls)
        self._register(schema.TOPIC_TF, FrameTransforms)
        self._register(schema.TOPIC_JOINTS, JointStates)
        self._register(schema.TOPIC_SCENE, SceneUpdate)
        name, encoding, data = STRING_SCHEMA
        sid = self._w.register_schema(name=name, encoding=encoding, data=data)
        self._channels[schema.TOPIC_ROBOT_DESCRIPTION] = self._w.register_channel(
            topic=schema.TOPIC_ROBOT_DESCRIPTION, message_encoding="cdr", schema_id=sid
        )
        self._w.add_metadata(schema.RECORDING_METADATA, header.to_metadata())
        self._scene = SceneChannels(
            self._add, self._add_raw, self._add_run, header.robot_urdf, header.layout
        )
        #: log times start at the recorded start time (the header's ``start_time_ns``)
        self._clock_ns = header.start_time_ns or 0
        self.counts = {"episodes": 0, "triplets": 0, "steps": 0, "interventions": 0}
        self._closed = False

    def _register(self, topic: str, cls: type) -> None:
        fds = build_file_descriptor_set(cls)
        sid = self._w.register_schema(
            name=cls.DESCRIPTOR.full_name, encoding="protobuf", data=fds.SerializeToString()
        )
        self._channels[topic] = self._w.register_channel(
            topic=topic, message_encoding="protobuf", schema_id=sid
        )

    def _add(self, topic: str, t_ns: int, msg, seq: int = 0) -> None:
        self._w.add_message(
            self._channels[topic],
            log_time=t_ns,
            data=msg.SerializeToString(),
            publish_time=t_ns,
            sequence=seq,
        )

    def _add_raw(self, topic: str, t_ns: int, data: bytes, seq: int = 0) -> None:
        self._w.add_message(
            self._channels[topic], log_time=t_ns, data=data, publish_time=t_ns, sequence=seq
        )

    def _add_run(self, topic: str, t_ns: list[int], data: list[bytes], seq: int = 0) -> None:
        """Messages ``data`` at log times ``t_ns``, their sequence numbers from ``seq`` on."""
        channel = self._channels[topic]
        for k, (t, message) in enumerate(zip(t_ns, data, strict=True)):
            self._w.add_message(
                channel, log_time=int(t), data=message, publish_time=int(t), sequence=seq + k
            )

    def write_episode(self, ep: Episode, links: list[TripletLink] = ()) -> None:
        """Write one finished episode (and the triplets it completes), then flush it to disk."""
        base = self._clock_ns
        t_ns = base + np.round(ep.times * _NS).astype(np.int64)
        info = codec.info_to_proto(ep)
        self._add(schema.TOPIC_EPISODE, base, info)
        self._write_steps(ep, t_ns)
        self._scene.episode(self._denorm(ep.observations), t_ns)
        for ev in ep.interventions:
            self._add(
                schema.TOPIC_INTERVENTION,
                int(t_ns[min(ev.episode_step, len(ep))]),
                codec.event_to_proto(ev, ep.episode, ep.triplet),
            )
        for link in links:
            self._add(schema.TOPIC_TRIPLET, int(t_ns[-1]), codec.link_to_proto(link))
        self._w.flush()  # closes the episode's chunk: readable by any MCAP reader from now on
        self._w.add_attachment(
            create_time=0,
            log_time=int(t_ns[-1]),
            name=f"{schema.EPISODE_ATTACHMENT_PREFIX}{ep.episode:08d}",
            media_type=schema.EPISODE_BLOCK_MEDIA_TYPE,
            data=codec.episode_to_block(ep, links, info),
        )
        self._stream.flush()
        step = float(ep.times[1] - ep.times[0]) if len(ep) else 0.0
        self._clock_ns = int(t_ns[-1]) + int(round(step * _NS))
        self.counts["episodes"] += 1
        self.counts["steps"] += len(ep)
        self.counts["triplets"] += len(links)
        self.counts["interventions"] += len(ep.interventions)

    def _write_steps(self, ep: Episode, t_ns: np.ndarray) -> None:
        times = t_ns.tolist()
        first = schema.StepMsg(episode=ep.episode, index=0, time=float(ep.times[0]))
        first.observation[:] = ep.observations[0].tolist()  # no action, no reward yet
        self._add(schema.TOPIC_STEP, times[0], first)
        if not len(ep):
            return
        n = len(ep)
        columns = [np.full(n, ep.episode), np.arange(1, n + 1), ep.times[1:], ep.rewards]
        columns += [ep.fractional_success, *ep.observations[1:].T, *ep.actions.T]
        steps = codec.serialise_rows(
            schema.StepMsg, _step_setter(ep.observations.shape[1]), columns
        )
        self._add_run(schema.TOPIC_STEP, times[1:], steps, 1)

    def close(self, complete: bool = True, rename: bool = True) -> Path:
        """Finish the file. ``complete=False`` leaves the indexed file under its partial name;
        ``rename=False`` marks it complete but leaves the renaming to the caller."""
        if self._closed:
            return self.path if complete and rename else self.partial
        self._closed = True
        self._w.add_metadata(
            schema.SUMMARY_METADATA,
            {**{k: str(v) for k, v in self.counts.items()}, "complete": str(complete).lower()},
        )
        self._w.finish()
        self._stream.close()
        if not (complete and rename):
            return self.partial
        os.replace(self.partial, self.path)
        return self.path

    def __enter__(self) -> RecordingWriter:
        return self

    def __exit__(
        self, exc_type: type | None, exc: BaseException | None, tb: TracebackType | None
    ) -> None:
        # On an error or Ctrl-C, keep every finished episode in an indexed .partial file.
        self.close(complete=exc_type is None)
