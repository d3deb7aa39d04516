"""Plain numpy array files (``.npy``, ``.npz``) read without trusting the shapes they claim.

``np.load`` allocates the array a header describes before it reads the data, so a header
claiming a shape of 10**12 floats is a ``MemoryError`` from a file of a few bytes. Here a
``.npy`` file is memory-mapped first (numpy itself refuses a shape larger than the file) and
every member of an ``.npz`` archive has its header's size compared with the member's size (and
that with the archive's) before anything is allocated. Object arrays are never loaded (no
pickle). A file that is not what it claims raises :class:`ArrayFileError` (a ``ValueError``).

Example:
    >>> import numpy as np
    >>> from cfdata.base.arrays import load_npy, load_npz
    >>> import pathlib, tempfile
    >>> tmp = pathlib.Path(tempfile.mkdtemp())
    >>> np.save(tmp / "a.npy", np.arange(3.0))
    >>> load_npy(tmp / "a.npy")
    array([0., 1., 2.])
    >>> np.savez(tmp / "b.npz", x=np.ones((2, 2)), n=np.int64(5))
    >>> sorted((k, v.shape) for k, v in load_npz(tmp / "b.npz").items())
    [('n', ()), ('x', (2, 2))]
"""

from __future__ import annotations

import math
import zipfile
from collections.abc import Iterator, Mapping
from pathlib import Path

import numpy as np

#: deflate expands at most about 1032 to 1
_DEFLATE_RATIO = 1032


class ArrayFileError(ValueError):
    """An array file that is not a plain array of the size it claims."""


def _plain(dtype: np.dtype, where: str) -> None:
    if dtype.hasobject:
        raise ArrayFileError(f"{where} holds Python objects (pickled), never loaded")


def load_npy(path: str | Path) -> np.ndarray:
    """The array in ``path``, copied into memory after numpy's memory map has checked that the
    file holds the shape its header claims."""
    try:
        mapped = np.load(path, mmap_mode="r", allow_pickle=False)
    except ValueError as exc:
        if "object" in str(exc) or "pickle" in str(exc):
            raise ArrayFileError(f"{path} holds Python objects (pickled), never loaded") from None
        raise ArrayFileError(f"{path}: not a plain array file ({exc})") from None
    if not isinstance(mapped, np.ndarray):
        raise ArrayFileError(f"{path}: not a .npy file")
    _plain(mapped.dtype, str(path))
    return np.array(mapped)


def _header(fp) -> tuple[tuple[int, ...], bool, np.dtype]:
    version = np.lib.format.read_magic(fp)
    if version == (1, 0):
        return np.lib.format.read_array_header_1_0(fp)
    if version == (2, 0):
        return np.lib.format.read_array_header_2_0(fp)
    raise ArrayFileError(f"array format version {version} is not read")


def _check_member(z: zipfile.ZipFile, info: zipfile.ZipInfo, archive: int, where: str) -> None:
    if info.compress_size > archive:
        raise ArrayFileError(f"{where}: claims {info.compress_size} bytes in a smaller archive")
    if info.compress_type == zipfile.ZIP_STORED:
        if info.file_size != info.compress_size:
            raise ArrayFileError(f"{where}: stored with two sizes")
    elif info.compress_type == zipfile.ZIP_DEFLATED:
        if info.file_size > _DEFLATE_RATIO * info.compress_size + 1024:
            raise ArrayFileError(f"{where}: claims more than its compressed bytes can hold")
    else:
        raise ArrayFileError(f"{where}: compression {info.compress_type} is not read")
    with z.open(info) as fp:
        shape, _, dtype = _header(fp)
        _plain(dtype, where)
        nbytes = math.prod(shape) * dtype.itemsize
        if nbytes != info.file_size - fp.tell():
            raise ArrayFileError(
                f"{where}: its header claims {nbytes} bytes, it holds {info.file_size - fp.tell()}"
            )


class Npz(Mapping[str, np.ndarray]):
    """The arrays of an ``.npz`` archive by name, every member's header checked at opening and
    each array read when it is asked for (one in memory at a time, as ``np.load`` gives)."""

    def __init__(self, path: Path, names: dict[str, str]) -> None:
        self.path = path
        self._members = names

    def __getitem__(self, name: str) -> np.ndarray:
        member = self._members[name]
        try:
            with zipfile.ZipFile(self.path) as z, z.open(member) as fp:
                return np.lib.format.read_array(fp, allow_pickle=False)
        except (zipfile.BadZipFile, EOFError, ValueError, OSError, RuntimeError) as exc:
            raise ArrayFileError(f"{self.path}[{name}]: unreadable ({exc})") from None

    def __iter__(self) -> Iterator[str]:
        return iter(self._members)

    def __len__(self) -> int:
        return len(self._members)


def load_npz(path: str | Path) -> Npz:
    """The archive ``path``, every member checked before any array is allocated."""
    path = Path(path)
    try:
        archive = path.stat().st_size
        with zipfile.ZipFile(path) as z:
            names = {}
            for info in z.infolist():
                name = info.filename.removesuffix(".npy")
                _check_member(z, info, archive, f"{path}[{name}]")
                names[name] = info.filename
        return Npz(path, names)
    except ArrayFileError:
        raise
    except (zipfile.BadZipFile, EOFError, ValueError, KeyError, RuntimeError) as exc:
        # RuntimeError and NotImplementedError: encrypted or unsupported members
        raise ArrayFileError(f"{path}: not a plain .npz archive ({exc})") from None


__all__ = ["ArrayFileError", "load_npy", "load_npz"]
