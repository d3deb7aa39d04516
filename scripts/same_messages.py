"""Whether two MCAP files hold the same messages, decoded (python scripts/same_messages.py A B).

Every message (topic, times, sequence, and the protobuf message its bytes decode to; other
encodings compared as bytes), every attachment and every metadata record, in file order.
Exits 0 when the same, 1 (and says where first) when not. For a change to how bytes are
written that must not change what any reader decodes.
"""

from __future__ import annotations

import sys
from collections.abc import Iterator

from google.protobuf import descriptor_pb2, descriptor_pool, message_factory
from mcap.reader import make_reader

_CLASSES: dict[tuple[str, bytes], type] = {}  # one class per schema: equal across the files


def _decoder(schema):
    if schema is None or schema.encoding != "protobuf":
        return lambda data: data
    key = (schema.name, schema.data)
    if key in _CLASSES:
        return _CLASSES[key].FromString
    files = descriptor_pb2.FileDescriptorSet.FromString(schema.data)
    pool = descriptor_pool.DescriptorPool()
    for f in files.file:
        pool.Add(f)
    cls = message_factory.GetMessageClass(pool.FindMessageTypeByName(schema.name))
    _CLASSES[key] = cls
    return cls.FromString


def records(path: str) -> Iterator[tuple]:
    with open(path, "rb") as f:
        reader = make_reader(f)
        decoders: dict[int, object] = {}
        for schema, channel, msg in reader.iter_messages(log_time_order=False):
            if channel.id not in decoders:
                decoders[channel.id] = _decoder(schema)
            decoded = decoders[channel.id](msg.data)
            yield ("message", channel.topic, msg.log_time, msg.publish_time, msg.sequence, decoded)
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
