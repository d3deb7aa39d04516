"""The stencil serialiser against the protobuf library, on the writer's own messages."""

from __future__ import annotations

import numpy as np
import pytest
from foxglove_schemas_protobuf.Vector3_pb2 import Vector3

from cfdata.data.urdf import Kinematics, trifinger_urdf
from cfdata.format import scene_channels, schema
from cfdata.format.stencil import Stencil, varint_bytes, varint_length
from cfdata.format.writer import _step_setter


def _library(make, setter, columns: list[np.ndarray]) -> list[bytes]:
    """The same messages, each made, filled and serialised by the library on its own."""
    out = []
    for row in zip(*(c.tolist() for c in columns), strict=True):
        msg = make()
        setter(msg)(row)
        out.append(msg.SerializeToString())
    return out


def _setter(fill):
    """A setter from fill(msg, row)."""
    return lambda msg: lambda row: fill(msg, row)


def _check(make, setter, kinds, columns: list[np.ndarray]) -> int:
    """Every message decodes as the library's; returns how many were byte-identical too."""
    ours, theirs = (
        Stencil(make, setter, kinds, min_rows=0).encode(columns),
        _library(make, setter, columns),
    )
    assert Stencil(make, setter, kinds, min_rows=len(columns[0]) + 1).encode(columns) == theirs
    assert len(ours) == len(theirs) == len(columns[0])
    same = 0
    for a, b, *row in zip(ours, theirs, *columns, strict=True):
        assert type(make()).FromString(a) == type(make()).FromString(b)
        if all(v != 0 for v in row):  # nothing proto3 leaves out: the library's very bytes
            assert a == b
            same += 1
    return same


def _random_columns(rng, kinds, n: int, zeros: bool = True) -> list[np.ndarray]:
    cols = []
    for kind in kinds:
        if kind == "varint":  # across the 1-, 2- and 5-byte lengths, and 0
            lengths = [1, 127, 128, 16383, 16384, 999_999_999, 2**31 - 1] + [0] * zeros
            cols.append(rng.choice(lengths, n))
        else:
            col = rng.normal(size=n) * 10.0 ** rng.integers(-3, 4, n)
            if zeros:
                col[rng.random(n) < 0.1] = 0.0
                col[rng.random(n) < 0.05] = -0.0
            cols.append(col.astype(np.float32) if kind == "float" else col)
    return cols


def test_steps_decode_as_the_library_writes_them():
    rng = np.random.default_rng(0)
    kinds = ["varint", "varint", "double", "double", "double"] + ["float"] * (56 + 9)
    _check(schema.StepMsg, _step_setter(56), kinds, _random_columns(rng, kinds, 300))
    assert (
        _check(schema.StepMsg, _step_setter(56), kinds, _random_columns(rng, kinds, 50, False))
        == 50
    )


def test_tf_and_joint_states_decode_as_the_library_writes_them():
    rng = np.random.default_rng(1)
    channels = scene_channels.SceneChannels(None, None, None, trifinger_urdf())
    assert isinstance(channels.kinematics, Kinematics)
    tf_kinds = ["varint"] * 2 + ["double"] * (14 + 4 * len(channels.kinematics.actuated))
    columns = _random_columns(rng, tf_kinds, 200)
    columns[0] = rng.integers(0, 2**34, 200)  # seconds of today's clock and of 0
    columns[0][:5] = 0
    _check(channels._transforms, scene_channels._transforms_setter, tf_kinds, columns)
    js_kinds = ["varint"] * 2 + ["double"] * 18
    _check(scene_channels._joint_states, scene_channels._joints_setter, js_kinds, columns[:20])


def test_nan_and_float64_values_are_the_librarys_bytes():
    """A NaN keeps its bits; float64 values of a float field round as the library rounds them."""
    kinds = ["double", "float"]

    def fill(msg, row):
        msg.time, msg.observation[:] = row[0], [row[1]]

    columns = [np.array([np.nan, 1.5, -np.inf]), np.array([0.1, 1 / 3, np.nan])]  # float64
    assert _check(schema.StepMsg, _setter(fill), kinds, columns) == 3


def test_rows_keep_their_order_across_varint_lengths():
    stencil = Stencil(
        schema.StepMsg, _setter(lambda m, r: setattr(m, "index", r[0])), ["varint"], min_rows=0
    )
    index = np.array([5, 300, 0, 70_000, 1, 128])
    decoded = [schema.StepMsg.FromString(b).index for b in stencil.encode([index])]
    assert decoded == index.tolist()


def test_varint_lengths_and_bytes_match_the_library():
    values = np.array([0, 1, 127, 128, 2**14 - 1, 2**14, 2**28, 2**35 - 1, 2**35, 2**62])
    lengths = varint_length(values)
    for v, n in zip(values.tolist(), lengths.tolist(), strict=True):
        assert n == len(_varint(v)), v
        assert bytes(varint_bytes(np.array([v]), n)[0]) == _varint(v)


def _varint(v: int) -> bytes:
    """The library's varint of ``v``: a uint64 field's bytes after its tag."""
    from google.protobuf.wrappers_pb2 import UInt64Value

    return UInt64Value(value=v).SerializeToString()[1:] if v else b"\0"


def test_what_a_stencil_cannot_write_is_refused():
    with pytest.raises(ValueError, match="give integers"):  # on the short-run path too
        Stencil(schema.StepMsg, _setter(lambda m, r: None), ["varint"]).encode([np.zeros(2)])
    with pytest.raises(ValueError, match="values >= 0"):
        Stencil(
            schema.StepMsg, _setter(lambda m, r: setattr(m, "index", r[0])), ["varint"], min_rows=0
        ).encode([np.array([-1])])
    with pytest.raises(ValueError, match="unknown kinds"):
        Stencil(Vector3, _setter(lambda m, r: None), ["int"])
    with pytest.raises(ValueError, match="3 numbers"):
        Stencil(Vector3, _setter(lambda m, r: None), ["double"] * 3).encode([np.zeros(2)])

    def ignores(msg, row):  # a number that changes nothing in the message
        msg.x = row[0]

    with pytest.raises(ValueError, match="number 1 is not one double"):
        Stencil(Vector3, _setter(ignores), ["double"] * 2, min_rows=0).encode(
            [np.zeros(1), np.zeros(1)]
        )

    def scales(msg, row):  # the setter writes another value than the number it is given
        msg.x = 2 * row[0]

    with pytest.raises(ValueError, match="not written as a plain double"):
        Stencil(Vector3, _setter(scales), ["double"], min_rows=0).encode([np.zeros(1)])

    def two(msg, row):
        msg.x, msg.y = row

    with pytest.raises(ValueError, match="one length"):
        Stencil(Vector3, _setter(two), ["double"] * 2).encode([np.zeros(3), np.zeros(2)])


@pytest.mark.parametrize("count", [15, 16, 17])
def test_rows_are_grouped_by_every_varints_length_however_many(count):
    """Rows differ only in the lengths of their last or of their first and last varints (a
    packed repeated field of ``count`` varints): each row keeps its own lengths."""
    from google.protobuf.descriptor_pb2 import SourceCodeInfo

    def fill(msg, row):
        msg.path[:] = row

    last = [np.full(40, 5) for _ in range(count)]
    last[-1] = np.where(np.arange(40) % 2, 5, 2**21)
    swapped = [np.full(40, 5) for _ in range(count)]
    swapped[0], swapped[-1] = last[-1], last[-1][::-1].copy()
    for columns in (last, swapped):
        same = _check(SourceCodeInfo.Location, _setter(fill), ["varint"] * count, columns)
        assert same == 40
