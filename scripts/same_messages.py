"""Whether two MCAP files hold the same messages, decoded (python scripts/same_messages.py A B).

Every message (topic, times, sequence, and the protobuf message its bytes decode to, through
mcap-protobuf's decoder; other encodings compared as bytes), every attachment and every metadata
record, in file order. Exits 0 when the same, 1 (and says where first) when not. For a change
to how bytes are written that must not change what any reader decodes.
"""

from __future__ import annotations

import sys
from collections.abc import Iterator

from google.protobuf.message import Message
from mcap.decoder import DecoderFactory
from mcap.reader import make_reader
from mcap_protobuf.decoder import DecoderFactory as ProtobufDecoderFactory


class _AsBytes(DecoderFactory):
    """Any encoding protobuf's factory does not take (the CDR /robot_description): its bytes."""

    def decoder_for(self, message_encoding, schema):
        return lambda data: data


def _canonical(decoded) -> object:
    """A decoded protobuf message as the library serialises it deterministically (equal for
    equal messages, whichever file's classes decoded them); other payloads as they are."""
    return (
        decoded.SerializeToString(deterministic=True) if isinstance(decoded, Message) else decoded
    )


def records(path: str) -> Iterator[tuple]:
    with open(path, "rb") as f:
        reader = make_reader(f, decoder_factories=[ProtobufDecoderFactory(), _AsBytes()])
        for _, channel, msg, decoded in reader.iter_decoded_messages(log_time_order=False):
            yield (
                "message",
                channel.topic,
                msg.log_time,
                msg.publish_time,
                msg.sequence,
                _canonical(decoded),
            )
        for a in reader.iter_attachments():
            yield ("attachment", a.name, a.media_type, a.log_time, a.data)
        for m in reader.iter_metadata():
            yield ("metadata", m.name, m.metadata)


def main(a: str, b: str) -> int:
    left, right = list(records(a)), list(records(b))
    for i, (x, y) in enumerate(zip(left, right, strict=False)):
        if x != y:
            print(f"record {i} differs: {str(x[:3])[:200]}")
            return 1
    if len(left) != len(right):
        print(f"{len(left)} records against {len(right)}")
        return 1
    return 0


if __name__ == "__main__":
    sys.exit(main(*sys.argv[1:3]))
