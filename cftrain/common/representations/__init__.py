"""The representation arms: what an agent appends to its observation. Each module of this
package is one arm, and its name (``_`` read as ``-``) is its ``--rep-mode``.

An arm module defines one :class:`~cftrain.common.representations.base.Representation`
subclass and ends with ``ARM = ThatClass()``. The class says whether the arm needs a CF model,
whether it is PRIVILEGED, whether it reads the true confounders, and builds what every stage
needs: the training wrapper, the agent's parts at evaluation and in causalcf-iter's recordings,
the evaluation pipeline, and (for the shuffled control) its run's pool.

Adding an arm is one module here, its tests
(``tests/cftrain/common/representations/test_NAME.py``) and its page
(``docs/representations/NAME.md``); ``tests/cftrain/common/representations/test_registry.py``
checks that each arm has all three and that ``cftrain sac --help`` lists it. Listing the arms
imports none of them, so that the command line starts without gymnasium and torch.

Example:
    >>> from cftrain.common.representations import get, names
    >>> names()
    ['constant', 'none', 'online', 'oracle', 'probe-privileged', 'shuffled']
    >>> get("oracle").privileged, get("oracle").needs_cf_model
    (True, False)
"""

from __future__ import annotations

import functools
import importlib
import pkgutil
from typing import TYPE_CHECKING

from cfdata.base.errors import ConfigError

if TYPE_CHECKING:
    from cftrain.common.representations.base import Representation

#: Older names still read from run folders' ``config.json``.
ALIASES = {"episode": "probe-privileged"}
_SKIP = {"base"}


@functools.cache
def _names() -> tuple[str, ...]:
    """Every arm, by name, sorted (its module's name with ``-`` for ``_``)."""
    found = (m.name for m in pkgutil.iter_modules(__path__))
    return tuple(
        sorted(n.replace("_", "-") for n in found if not n.startswith("_") and n not in _SKIP)
    )


def names() -> list[str]:
    """Every arm, by name, sorted (the package read once a process)."""
    return list(_names())


def canonical(name: str) -> str:
    """``name`` as a registered arm's name (an older alias read as its arm); one line naming
    the arms if there is none."""
    name = ALIASES.get(name, name)
    if name not in names():
        raise ConfigError(f"--rep-mode {name!r}: choose one of {', '.join(names())}")
    return name


def get(name: str) -> Representation:
    """The arm ``name`` (or an alias of it)."""
    module = importlib.import_module(f"{__name__}.{canonical(name).replace('-', '_')}")
    return module.ARM


def help_text() -> str:
    """``--rep-mode``'s help: the arms by name (read without importing any of them)."""
    return (
        f"what the agent appends to its observation: {', '.join(names())} (each a module of "
        "cftrain.common.representations with its page in docs/representations/, which says "
        "whether it is PRIVILEGED); default: constant with a CF model, none without"
    )
