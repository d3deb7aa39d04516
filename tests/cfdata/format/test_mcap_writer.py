import io
import random

import pytest
from mcap.reader import make_reader
from mcap.writer import CompressionType, Writer

from cfdata.format.mcap_writer import McapWriter


def _both(rng: random.Random, chunk_size: int, compression: str) -> tuple[bytes, bytes]:
    """The same calls into the library's writer (messages one by one) and ours (in runs)."""
    lib_out, our_out = io.BytesIO(), io.BytesIO()
    kind = CompressionType.ZSTD if compression else CompressionType.NONE
    lib = Writer(lib_out, chunk_size=chunk_size, compression=kind, enable_data_crcs=True)
    ours = McapWriter(our_out, chunk_size=chunk_size, compression=compression)
    both = (lib, ours)
    for w in both:
        w.start(profile="p", library="cfdata")
    channels = []
    for k in range(3):
        data = b"{}" * rng.randint(1, 50)
        (schema,) = {w.register_schema(f"s{k}", "jsonschema", data) for w in both}
        (channel,) = {w.register_channel(f"/t{k}", "json", schema, {"k": str(k)}) for w in both}
        channels.append(channel)
    for w in both:
        w.add_metadata("start", {"a": "b"})
    t = 1_000
    for episode in range(rng.randint(1, 6)):
        for _ in range(rng.randint(0, 4)):
            channel, n = rng.choice(channels), rng.randint(0, 300)
            times = [t + rng.randint(-5, 50) for _ in range(n)]  # not in order: min/max kept
            t += 60
            data = [rng.randbytes(rng.randint(0, 40)) for _ in range(n)]
            seqs = [rng.randint(0, 2**32 - 1) for _ in range(n)]
            for log, d, s in zip(times, data, seqs, strict=True):
                lib.add_message(channel, log_time=log, data=d, publish_time=log + 1, sequence=s)
            ours.add_messages(channel, times, data, [x + 1 for x in times], seqs)
            if rng.random() < 0.3:
                for w in both:
                    w.add_message(channel, log_time=t, data=b"one", publish_time=t, sequence=3)
        for w in both:
            w.flush()
            w.add_attachment(
                create_time=1, log_time=t, name=f"a{episode}", media_type="x", data=b"z"
            )
    for w in both:
        w.add_metadata("end", {"k": "v"})
        w.finish()
    return lib_out.getvalue(), our_out.getvalue()


@pytest.mark.parametrize("seed", range(24))
def test_runs_of_messages_give_the_librarys_bytes(seed):
    rng = random.Random(seed)
    chunk_size = rng.choice([100, 700, 4_000, 1 << 20])  # chunks closed inside a run, and not
    lib, ours = _both(rng, chunk_size, rng.choice(["zstd", ""]))
    assert ours == lib


def test_a_small_chunk_size_splits_a_run_and_every_message_reads_back():
    out = io.BytesIO()
    w = McapWriter(out, chunk_size=500)
    w.start()
    channel = w.register_channel("/a", "json", w.register_schema("a", "jsonschema", b"{}"))
    data = [str(i).encode() * 10 for i in range(200)]
    w.add_messages(channel, range(200), data, sequences=range(200))
    w.finish()
    reader = make_reader(io.BytesIO(out.getvalue()), validate_crcs=True)
    summary = reader.get_summary()
    assert summary.statistics.chunk_count > 5
    assert summary.statistics.channel_message_counts == {channel: 200}
    got = [(m.log_time, m.sequence, m.data) for _, _, m in reader.iter_messages()]
    assert got == [(i, i, d) for i, d in enumerate(data)]


def test_mismatched_lengths_and_unknown_compression_are_refused():
    with pytest.raises(ValueError, match="compression"):
        McapWriter(io.BytesIO(), compression="lz4")
    w = McapWriter(io.BytesIO())
    w.start()
    channel = w.register_channel("/a", "json", 0)
    with pytest.raises(ValueError, match="one log time"):
        w.add_messages(channel, [1, 2], [b"a"])


def test_a_chunk_filled_to_its_size_exactly_stays_open_as_in_the_library():
    outs = io.BytesIO(), io.BytesIO()
    lib = Writer(outs[0], chunk_size=5 * 41, enable_data_crcs=True)  # five 41-byte records
    ours = McapWriter(outs[1], chunk_size=5 * 41)
    data = [bytes([i]) * 10 for i in range(40)]
    for w in (lib, ours):
        w.start(library="cfdata")
        w.register_channel("/a", "raw", 0)
    for i, d in enumerate(data):
        lib.add_message(1, log_time=i, data=d, publish_time=i)
    ours.add_messages(1, range(40), data)
    for w in (lib, ours):
        w.finish()
    assert outs[1].getvalue() == outs[0].getvalue()


def test_times_up_to_2_64_and_the_default_library_name_are_the_librarys():
    outs = io.BytesIO(), io.BytesIO()
    lib, ours = Writer(outs[0], enable_data_crcs=True), McapWriter(outs[1])
    times = [2**63 + 1, 5, 2**64 - 1]
    for w in (lib, ours):
        w.start()
        w.register_channel("/a", "raw", 0)
    for t in times:
        lib.add_message(1, log_time=t, data=b"x", publish_time=t)
    ours.add_messages(1, times, [b"x"] * 3)
    for w in (lib, ours):
        w.add_message(1, log_time=2**63, data=b"y", publish_time=0)
        w.finish()
    assert outs[1].getvalue() == outs[0].getvalue()
