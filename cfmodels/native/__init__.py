"""The default model's recurrent loops in C++ (``fused.cpp``), built once per machine.

:func:`kernels` builds the extension with ``torch.utils.cpp_extension`` the first time it is
asked for (a C++ compiler and ninja are needed; about a minute) in the toolkit's cache folder
(``$XDG_CACHE_HOME/causalcf/native/<key>``, one folder per source text, torch version, Python
and platform, the source copied in), and loads it from there afterwards (about 0.25 s). Where
it cannot be built it says why in one line and returns None: the callers then run the same loops
from Python (:mod:`cfmodels.fused_rollout`, ``nn.GRU``), the same values up to float rounding.
``CFMODELS_NATIVE=0`` asks for the Python loops.
"""

from __future__ import annotations

import functools
import hashlib
import os
import platform
import shutil
import sys
from pathlib import Path
from types import ModuleType

import torch

from cfdata.base.atomic import write_bytes
from cfdata.base.cachedir import cache_root

SOURCE = Path(__file__).with_name("fused.cpp")
#: Set to 0 for the Python loops (comparisons, or a machine without a compiler).
ENV = "CFMODELS_NATIVE"


def enabled() -> bool:
    """Whether the C++ loops are asked for (``CFMODELS_NATIVE`` is not 0)."""
    return os.environ.get(ENV, "1") != "0"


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
    from torch.utils import cpp_extension

    name = f"cfmodels_fused_{folder.name}"  # one name per source: torch never renames it
    if not (folder / f"{name}.so").exists():
        print("cfmodels: building the C++ rollout (once, about a minute)...", file=sys.stderr)
    copy = folder / source.name  # the build refers to this path, the same for every checkout
    _ninja_on_path()
    try:
        folder.mkdir(parents=True, exist_ok=True)
        text = source.read_bytes()
        if not copy.exists() or copy.read_bytes() != text:
            write_bytes(copy, text)  # whole or not at all: another process may be compiling it
        return cpp_extension.load(
            name, [str(copy)], extra_cflags=["-O2"], build_directory=str(folder)
        )
    except (OSError, RuntimeError, ImportError) as err:
        print(
            f"cfmodels: the C++ rollout could not be built ({_reason(err)}); using the Python "
            f"loops (same values, slower; {ENV}=0 skips the build)",
            file=sys.stderr,
        )
        return None


def _ninja_on_path() -> None:
    """Put the ``ninja`` package's binary on PATH when no ninja is there (a venv not activated)."""
    if shutil.which("ninja") is None:
        try:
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
