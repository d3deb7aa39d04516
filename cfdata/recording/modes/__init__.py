"""The recording modes: each module of this package is one, and its name is its ``--mode``.

A mode module defines one :class:`~cfdata.recording.modes.base.RecordingMode` subclass and ends
with ``MODE = ThatClass()``. The class says what the mode latches by default, whether it needs a
do-intervention, the rules a config of it must keep, and turns one item index into finished
episodes and triplet links (``item(gen, index, seed)``, with the helpers of
:class:`cfdata.recording.items.ItemGenerator`).

Adding a mode is one module here, its tests (``tests/cfdata/recording/modes/test_NAME.py``) and
its row in the modes table of ``docs/recording.md``;
``tests/cfdata/recording/modes/test_registry.py`` checks that each mode has both and that
``cfdata record --help`` lists it.

Example:
    >>> from cfdata.recording.modes import get, names
    >>> names()
    ['counterfactual', 'paper', 'plain']
    >>> get("plain").needs_do_intervention
    False
"""

from __future__ import annotations

import functools
import importlib
import pkgutil
from typing import TYPE_CHECKING

from cfdata.base.errors import ConfigError

if TYPE_CHECKING:
    from cfdata.recording.modes.base import RecordingMode

_SKIP = {"base"}


@functools.cache
def _names() -> tuple[str, ...]:
    """Every mode, by name (the modules of this package), sorted."""
    found = (m.name for m in pkgutil.iter_modules(__path__))
    return tuple(sorted(n for n in found if not n.startswith("_") and n not in _SKIP))


def names() -> list[str]:
    """Every mode, by name, sorted (the package read once a process)."""
    return list(_names())


def check_name(name: str) -> str:
    """``name`` if it is a mode's; one line naming the modes if not."""
    if name not in names():
        raise ConfigError(f"--mode {name!r}: choose one of {', '.join(names())}")
    return name


def get(name: str) -> RecordingMode:
    """The mode ``name``."""
    return importlib.import_module(f"{__name__}.{check_name(name)}").MODE


def help_text() -> str:
    """``--mode``'s help: the modes by name (read without importing any of them)."""
    return (
        f"{', '.join(names())} (each a module of cfdata.recording.modes, described in "
        "docs/recording.md)"
    )
