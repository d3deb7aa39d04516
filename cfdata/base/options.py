"""Config fields that carry their own help: the one place a default and its help text live.

A command-line tool reads them (:func:`cfdata.shell.config_command`), so the help and the
defaults of a command cannot drift from its config dataclass.

Example:
    >>> from cfdata.base.options import option
    >>> from dataclasses import dataclass, fields
    >>> @dataclass(frozen=True)
    ... class RecordConfig:
    ...     count: int = option(10, "triplets, or episodes in plain mode")
    ...
    >>> RecordConfig().count, fields(RecordConfig)[0].metadata["help"]
    (10, 'triplets, or episodes in plain mode')
"""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import MISSING, field
from typing import Any

#: The ``--device`` choices of the commands that run torch.
DEVICES = ("auto", "cpu", "cuda")


def option(
    default: Any = MISSING,
    help: str = "",
    *,
    factory: Callable[[], Any] | None = None,
    parse: Callable[[str], Any] | None = None,
    text: str | None = None,
    cli: bool = True,
    multiple: bool = False,
    choices: tuple[str, ...] | None = None,
) -> Any:
    """A dataclass field with ``help``.

    ``parse``: the command line gives a string, turned into the value by ``parse``; ``text``: the
    string shown (and parsed) as the command-line default. ``multiple``: the option may be
    repeated; ``parse`` gets the list of strings. ``cli=False`` keeps the field off the command
    line (set by the library, or by another option). ``choices``: the values the command line
    accepts (shown in ``--help``; anything else is a one-line usage error).
    """
    meta = {
        "help": help,
        "parse": parse,
        "text": text,
        "cli": cli,
        "multiple": multiple,
        "choices": choices,
    }
    if factory is not None:
        return field(default_factory=factory, metadata=meta)
    return field(default=default, metadata=meta)
