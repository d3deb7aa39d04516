"""Array files read without trusting the shapes they claim."""

from __future__ import annotations

import io
import zipfile

import numpy as np
import pytest

from cfdata.base.arrays import ArrayFileError, load_npy, load_npz

HUGE = (10**12,)


def _header_only(shape=HUGE, descr="<f8") -> bytes:
    buf = io.BytesIO()
    header = {"descr": descr, "fortran_order": False, "shape": shape}
    np.lib.format.write_array_header_1_0(buf, header)
    return buf.getvalue() + b"\0" * 64


def test_plain_arrays_read_back(tmp_path):
    a = np.arange(12, dtype=np.float32).reshape(3, 4)
    np.save(tmp_path / "a.npy", a)
    assert np.array_equal(load_npy(tmp_path / "a.npy"), a)
    np.savez(tmp_path / "b.npz", a=a, pos=np.int64(3))
    np.savez_compressed(tmp_path / "c.npz", a=a)
    assert np.array_equal(load_npz(tmp_path / "b.npz")["a"], a)
    assert int(load_npz(tmp_path / "b.npz")["pos"]) == 3
    assert np.array_equal(load_npz(tmp_path / "c.npz")["a"], a)


def test_a_header_claiming_more_than_the_file_is_refused_without_allocating(tmp_path):
    (tmp_path / "big.npy").write_bytes(_header_only())
    with pytest.raises(ArrayFileError, match="not a plain array file"):
        load_npy(tmp_path / "big.npy")
    with zipfile.ZipFile(tmp_path / "big.npz", "w") as z:
        z.writestr("observations.npy", _header_only())
    with pytest.raises(ArrayFileError, match="claims 8000000000000 bytes"):
        load_npz(tmp_path / "big.npz")


def test_a_member_whose_sizes_disagree_is_refused(tmp_path):
    with zipfile.ZipFile(tmp_path / "x.npz", "w", zipfile.ZIP_DEFLATED) as z:
        z.writestr("a.npy", _header_only((4,)))
    data = bytearray((tmp_path / "x.npz").read_bytes())
    info = zipfile.ZipFile(tmp_path / "x.npz").infolist()[0]
    # the central directory's uncompressed size (offset 24 in its entry) claims 2**31
    central = data.rindex(b"PK\x01\x02")
    data[central + 24 : central + 28] = (2**31).to_bytes(4, "little")
    (tmp_path / "y.npz").write_bytes(bytes(data))
    assert info.file_size < 2**31
    with pytest.raises(ArrayFileError, match="claims more than its compressed bytes"):
        load_npz(tmp_path / "y.npz")


def test_object_arrays_are_never_loaded(tmp_path):
    np.save(tmp_path / "o.npy", np.array([{"a": 1}], dtype=object), allow_pickle=True)
    with pytest.raises(ArrayFileError, match="pickled"):
        load_npy(tmp_path / "o.npy")
    np.savez(tmp_path / "o.npz", o=np.array([{"a": 1}], dtype=object))
    with pytest.raises(ArrayFileError, match="pickled"):
        load_npz(tmp_path / "o.npz")


def test_not_an_array_file(tmp_path):
    (tmp_path / "t.npy").write_bytes(b"hello")
    (tmp_path / "t.npz").write_bytes(b"hello")
    with pytest.raises(ArrayFileError):
        load_npy(tmp_path / "t.npy")
    with pytest.raises(ArrayFileError):
        load_npz(tmp_path / "t.npz")


def test_an_encrypted_member_is_refused(tmp_path):
    np.savez(tmp_path / "e.npz", a=np.ones(3))
    data = bytearray((tmp_path / "e.npz").read_bytes())
    for signature, flags in ((b"PK\x03\x04", 6), (b"PK\x01\x02", 8)):
        pos = data.index(signature)
        data[pos + flags] |= 0x01  # the "encrypted" bit of the general-purpose flags
    (tmp_path / "e.npz").write_bytes(bytes(data))
    with pytest.raises(ArrayFileError):
        load_npz(tmp_path / "e.npz")
