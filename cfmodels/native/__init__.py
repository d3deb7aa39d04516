"""The default model's recurrent loops in C++ (``fused.cpp``), built once per machine.

:func:`kernels` builds the extension with ``torch.utils.cpp_extension`` the first time it is
asked for (a C++ compiler and ninja are needed; about a minute) in the toolkit's cache folder
(``$XDG_CACHE_HOME/causalcf/native/<key>``, one folder per source text, torch version, Python
and platform, the source copied in), and loads it from there afterwards (about 0.25 s). Where
it cannot be built it says why in one line and returns None: the callers then run the same loops
from Python (:mod:`cfmodels.fused_rollout`, ``nn.GRU``), the same values up to float rounding.
``CFMODELS_NATIVE=0`` asks for the Python loops.

A build that fails is recorded in its folder (``build-failed.json``: the compiler found, its
``--version`` line, ninja, torch, Python, the source's hash and the reason), so that a later
process (another command, each Ray worker) with the same key, compiler and ninja goes straight
to the Python loops, saying why in one line. Another compiler or ninja tries again, and so does
another source, torch or Python (another folder); to try again with the same ones, delete that
file or set ``CFMODELS_NATIVE_RETRY=1``.

One process at a time builds or loads a folder: it holds ``build.lock`` there (``fcntl.flock``,
which the kernel releases however the holder ends), waiting up to ``CFMODELS_NATIVE_TIMEOUT``
seconds (300) for another process's build before it runs the Python loops, saying so. Holding
it, it removes the ``lock`` file of torch's own build lock (``FileBaton``) if one is there: only
a build killed while holding that leaves it, and torch would otherwise wait on it forever.
"""

from __future__ import annotations

import contextlib
import fcntl
import functools
import hashlib
import os
import platform
import shutil
import subprocess
import sys
import time
from collections.abc import Iterator
from pathlib import Path
from types import ModuleType

import torch

from cfdata.base import jsonfile
from cfdata.base.atomic import write_bytes
from cfdata.base.cachedir import cache_root

SOURCE = Path(__file__).with_name("fused.cpp")
#: Set to 0 for the Python loops (comparisons, or a machine without a compiler).
ENV = "CFMODELS_NATIVE"
#: Set to 1 to build again where a build failed before with the same compiler and ninja.
RETRY_ENV = "CFMODELS_NATIVE_RETRY"
#: Seconds to wait for another process's build of the same folder (default :data:`TIMEOUT`).
TIMEOUT_ENV = "CFMODELS_NATIVE_TIMEOUT"
TIMEOUT = 300.0
#: A failed build's record, in the build folder.
FAILED = "build-failed.json"
#: The lock a process holds while it builds or loads a folder.
LOCK = "build.lock"
#: torch.utils.cpp_extension's own lock (a FileBaton: a file that exists while held).
TORCH_LOCK = "lock"


class BuildBusy(Exception):
    """Another process held the build lock for longer than the timeout (its pid, if known)."""


def enabled() -> bool:
    """Whether the C++ loops are asked for (``CFMODELS_NATIVE`` is not 0)."""
    return os.environ.get(ENV, "1") != "0"


def compiler() -> str | None:
    """The path of the C++ compiler torch's build runs (``$CXX``'s first word, else ``c++``),
    or None where there is none."""
    words = _cxx().split()
    return shutil.which(words[0]) if words else None


def _cxx() -> str:
    return os.environ.get("CXX", "c++")  # as torch.utils.cpp_extension reads it


@functools.cache
def _key(source: Path) -> str:
    what = f"{torch.__version__} {sys.version_info[:2]} {platform.machine()} {sys.platform}"
    return hashlib.sha256(source.read_bytes() + what.encode()).hexdigest()[:16]


def build_dir(source: Path = SOURCE) -> Path:
    """The extension's folder: one per source text, torch version, Python and platform."""
    return cache_root() / "native" / _key(source)


def kernels() -> ModuleType | None:
    """The built extension, or None (asked off, or it could not be built)."""
    return _load(SOURCE, build_dir(SOURCE)) if enabled() else None


@functools.cache
def _load(source: Path, folder: Path) -> ModuleType | None:
    _ninja_on_path()
    wait = _timeout()
    try:
        folder.mkdir(parents=True, exist_ok=True)
        with build_lock(folder, wait):
            return _build_unless_failed(source, folder)
    except BuildBusy as busy:
        _say(
            f"another process (pid {busy}) has held {folder / LOCK} for over {wait:g} s; using "
            f"the Python loops (same values, slower; {TIMEOUT_ENV} sets the wait)"
        )
    except OSError as err:  # the folder or its lock cannot be made
        _say(
            f"the C++ rollout could not be built ({_reason(err)}); using the Python loops (same "
            f"values, slower; {ENV}=0 skips the build)"
        )
    return None


def _build_unless_failed(source: Path, folder: Path) -> ModuleType | None:
    """The extension built (or loaded) in ``folder``, None where that fails or failed before
    with this compiler; called holding the folder's lock, so a failure is recorded in it before
    the next process looks."""
    record = folder / FAILED
    why = _recorded_failure(record)
    if why is not None:
        _say(
            f"the C++ rollout did not build here before ({why}); using the Python loops (same "
            f"values, slower; delete {record} or set {RETRY_ENV}=1 to try again, {ENV}=0 to "
            "skip the build)"
        )
        return None
    name = f"cfmodels_fused_{folder.name}"  # one name per source: torch never renames it
    built = (folder / f"{name}.so").exists()
    if not built:
        _say("building the C++ rollout (once, about a minute)...")
    try:
        ext = _build(name, source, folder, built)
    except (OSError, RuntimeError, ImportError) as err:
        if _lasting(err):
            _failed(source, folder, _reason(err))
        else:  # a full disk, a killed compiler, a .so that did not load: the next run retries
            _say(f"the C++ rollout could not be built ({_reason(err)}); using the Python loops")
        return None
    record.unlink(missing_ok=True)  # built after all (a retry, another compiler)
    return ext


def _build(name: str, source: Path, folder: Path, built: bool) -> ModuleType:
    """Build (where not ``built`` yet) and load the extension ``name`` in ``folder``."""
    # torch's extension builder (setuptools, the compiler's tooling): loaded only to build
    from torch.utils import cpp_extension

    if not built and compiler() is None:
        raise RuntimeError(f"no C++ compiler: {_cxx()!r} is not on PATH (install one or set CXX)")
    folder = folder.resolve()  # a linked cache builds at its own path, the same from run to run
    copy = folder / source.name  # the build refers to this path, the same for every checkout
    text = source.read_bytes()
    if not copy.exists() or copy.read_bytes() != text:
        write_bytes(copy, text)  # whole or not at all
    return cpp_extension.load(name, [str(copy)], extra_cflags=["-O2"], build_directory=str(folder))


def _lasting(err: BaseException) -> bool:
    """Whether a failed build will fail again on this toolchain: the compiler's own errors or no
    compiler (recorded), not a full disk, a compiler killed on the way or a load that failed."""
    text = str(err)
    compiled = "error:" in text or text.startswith("no C++ compiler")
    return isinstance(err, RuntimeError) and compiled and "Killed" not in text


def _failed(source: Path, folder: Path, reason: str) -> None:
    """Record a failed build in ``folder`` and say so in one line."""
    record = folder / FAILED
    try:
        jsonfile.write(record, _failure(source, reason))
        later = f"later runs skip the build until {record} is deleted or {RETRY_ENV}=1"
    except OSError:
        later = f"{ENV}=0 skips the build"
    _say(
        f"the C++ rollout could not be built ({reason}); using the Python loops (same values, "
        f"slower; {later})"
    )


def _failure(source: Path, reason: str) -> dict[str, str | None]:
    return {
        **_toolchain(),
        "torch": torch.__version__,
        "python": platform.python_version(),
        "source_sha256": hashlib.sha256(source.read_bytes()).hexdigest(),
        "reason": reason,
    }


def _toolchain() -> dict[str, str | None]:
    """What a build here depends on besides its folder's key: the compiler and ninja."""
    cxx = compiler()
    return {
        "compiler": cxx,
        "compiler_version": _first_line([cxx, "--version"]) if cxx else None,
        "ninja": shutil.which("ninja"),
    }


def _recorded_failure(record: Path) -> str | None:
    """The reason a build failed here before with this compiler and ninja; None: build."""
    if os.environ.get(RETRY_ENV, "0") != "0":
        return None
    try:
        failure = jsonfile.read(record)
    except (OSError, ValueError):
        return None  # none recorded (or unreadable): build
    if not isinstance(failure, dict):
        return None
    if any(failure.get(k) != v for k, v in _toolchain().items()):
        return None
    return str(failure.get("reason") or "no reason recorded")


@contextlib.contextmanager
def build_lock(folder: Path, timeout: float) -> Iterator[None]:
    """Hold ``folder``'s build lock for the block, waiting up to ``timeout`` seconds for another
    holder (then :class:`BuildBusy`); a lock torch's build left there is removed first."""
    fd = os.open(folder / LOCK, os.O_RDWR | os.O_CREAT, 0o644)
    try:
        if not _flock(fd, timeout):
            raise BuildBusy(os.pread(fd, 32, 0).decode(errors="replace").strip() or "unknown")
        os.ftruncate(fd, 0)
        os.pwrite(fd, str(os.getpid()).encode(), 0)
        (folder / TORCH_LOCK).unlink(missing_ok=True)  # only a killed build leaves it
        yield
    finally:
        os.close(fd)  # releases the lock


def _flock(fd: int, timeout: float) -> bool:
    """Lock ``fd`` exclusively: True once held, False when another held it for ``timeout`` s."""
    deadline = time.monotonic() + timeout
    while True:
        try:
            fcntl.flock(fd, fcntl.LOCK_EX | fcntl.LOCK_NB)
            return True
        except BlockingIOError:
            if time.monotonic() >= deadline:
                return False
            time.sleep(0.1)


def _timeout() -> float:
    """``CFMODELS_NATIVE_TIMEOUT`` in seconds (``inf``: no limit), else :data:`TIMEOUT`."""
    raw = os.environ.get(TIMEOUT_ENV, "")
    try:
        value = float(raw) if raw else TIMEOUT
    except ValueError:
        value = float("nan")
    if not value >= 0:  # negative or not a number
        _say(f"{TIMEOUT_ENV}={raw} is not a number of seconds; waiting up to {TIMEOUT:g} s")
        return TIMEOUT
    return value


def _say(line: str) -> None:
    print(f"cfmodels: {line}", file=sys.stderr)


def _first_line(cmd: list[str]) -> str | None:
    """The first non-empty line ``cmd`` writes to stdout, None where it cannot run."""
    try:
        out = subprocess.run(cmd, capture_output=True, text=True, timeout=30, check=False).stdout
    except (OSError, subprocess.SubprocessError):
        return None
    return next((line.strip() for line in out.splitlines() if line.strip()), None)


def _ninja_on_path() -> None:
    """Put the ``ninja`` package's binary on PATH when no ninja is there (a venv not activated)."""
    if shutil.which("ninja") is None:
        try:
            # ninja: imported where used, not at start-up
            import ninja
        except ImportError:
            return
        os.environ["PATH"] = os.pathsep.join([ninja.BIN_DIR, os.environ.get("PATH", "")])


def _reason(err: BaseException) -> str:
    """The compiler's first error line if it gave one, else the exception's first line."""
    lines = [line.strip() for line in str(err).splitlines() if line.strip()]
    errors = [line for line in lines if "error:" in line] or [
        line for line in lines if "error" in line.lower()
    ]
    return (errors or lines or [type(err).__name__])[0][:300]
