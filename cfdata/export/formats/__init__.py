"""The export formats: each module of this package is one, and its name is its ``--format``.

A format module holds, besides its writer:

- ``NEEDS``: the packages it imports (checked before any work, so that a missing one is one
  line with its install hint, :mod:`cfdata.base.install`);
- ``OPTIONS``: the names of the :class:`~cfdata.export.config.ExportConfig` fields that only it
  reads (another format given one is refused);
- ``write(files, cfg) -> str``: writes the export of ``files`` as ``cfg`` says and returns the
  one line ``cfdata export`` prints.

Adding a format is one module here, its tests (``tests/cfdata/export/formats/test_NAME.py``)
and its page (``docs/export/NAME.md``); ``tests/cfdata/export/test_formats.py`` checks that
each format has all three. Listing the formats imports none of them; checking a config's options
imports every format module, so a format's optional packages (its ``NEEDS`` beyond the base
install) are imported inside its functions only.

Example:
    >>> from cfdata.export.formats import load, names
    >>> names()
    ['lerobot', 'minari', 'parquet']
    >>> load("parquet").NEEDS
    ('pyarrow',)
"""

from __future__ import annotations

import importlib
import pkgutil
from types import ModuleType

from cfdata.base.errors import ConfigError


def names() -> list[str]:
    """Every format, by name (the modules of this package), sorted."""
    return sorted(m.name for m in pkgutil.iter_modules(__path__) if not m.name.startswith("_"))


def load(name: str) -> ModuleType:
    """The module of the format ``name``; one line naming the formats if there is none."""
    if name not in names():
        raise ConfigError(f"--format {name!r}: choose one of {', '.join(names())}")
    return importlib.import_module(f"{__name__}.{name}")
