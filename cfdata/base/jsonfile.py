"""Strict JSON for the files this toolkit writes: non-finite floats become ``null``.

``json.dumps`` writes ``NaN`` and ``Infinity`` by default, which strict JSON readers (browsers,
``jq``, most languages' parsers) refuse.

Example:
    >>> from cfdata.base.jsonfile import dumps
    >>> dumps({"a": float("nan"), "b": [1.0, float("inf")]})
    '{"a": null, "b": [1.0, null]}'
"""

from __future__ import annotations

import json
import math
from pathlib import Path
from typing import Any

from cfdata.base.atomic import write_text


def finite(obj: Any) -> Any:
    """``obj`` with every non-finite float (numpy scalars included) replaced by None."""
    if isinstance(obj, dict):
        return {k: finite(v) for k, v in obj.items()}
    if isinstance(obj, list | tuple):
        return [finite(v) for v in obj]
    if hasattr(obj, "item") and not isinstance(obj, str | bytes):  # numpy scalar
        obj = obj.item()
    if isinstance(obj, float) and not math.isfinite(obj):
        return None
    return obj


def dumps(obj: Any, indent: int | None = None) -> str:
    return json.dumps(finite(obj), indent=indent, allow_nan=False)


def write(path: Path, obj: Any) -> None:
    """Write ``obj`` as strict JSON to ``path`` through a temporary name."""
    write_text(path, dumps(obj, indent=2))


def read(path: Path) -> Any:
    return json.loads(Path(path).read_text())
