"""Options shared by the two Rerun views (``cfdata view``, ``cfmodels viz``)."""

from __future__ import annotations

from dataclasses import dataclass
from pathlib import Path

from cfdata.base.errors import ConfigError
from cfdata.base.options import option

#: The most positions one view shows (a viewer holds every one of them).
MAX_SELECTED = 100_000


def parse_indices(text: str | None) -> tuple[int, ...] | None:
    """``"0,3,7"`` or ``"2-5"`` -> positions; None or empty -> None.

    Example:
        >>> from cfdata.viz.config import parse_indices
        >>> parse_indices("0,3-5")
        (0, 3, 4, 5)
    """
    if text is None:
        return None
    if not text.strip():
        raise ConfigError("--triplets is empty; leave it out to show the first --limit")
    out: list[int] = []
    try:
        for part in text.split(","):
            a, _, b = part.strip().partition("-")
            if b and int(b) < int(a):
                raise ValueError
            first = int(a)
            last = int(b) if b else int(a)
            if len(out) + last - first + 1 > MAX_SELECTED:
                raise ConfigError(f"--triplets selects more than {MAX_SELECTED} positions")
            out.extend(range(first, last + 1))
    except ValueError:
        raise ConfigError(f"cannot read the indices {text!r}; give e.g. 0,3,7 or 2-5") from None
    return tuple(out)


@dataclass(frozen=True)
class ViewConfig:
    """What to show of a recording and where to write it."""

    file: Path | None = option(None, "a recording", cli=False)
    out: Path | None = option(None, "output .rrd (default: FILE with .rrd)")
    triplets: tuple[int, ...] | None = option(
        None,
        "positions to show, e.g. 0,3,7 or 2-5 (episodes of a plain recording)",
        parse=parse_indices,
    )
    limit: int = option(20, "without --triplets: how many to show")
    seed: int | None = option(None, "without --triplets: draw --limit at random with this seed")
    spawn: bool = option(False, "open the Rerun viewer on the file")
    serve: bool = option(
        False,
        "host the file in Rerun's web viewer and print the URL to open; serves until Ctrl-C",
    )
    bind: str = option(
        "127.0.0.1",
        "with --serve: the address to listen on (another than loopback: anyone who can reach "
        "it can read the data)",
    )
    port: int | None = option(None, "with --serve: the web page's port (default: a free one)")
    grpc_port: int | None = option(
        None, "with --serve: the port the data streams from (default: a free one)"
    )
    force: bool = option(False, "overwrite the outputs")
    allow_incomplete: bool = option(
        False, "read a recording whose writer did not finish (its complete episodes)"
    )

    def validate(self) -> ViewConfig:
        if self.file is None:
            raise ConfigError("no recording given")
        if self.limit < 1:
            raise ConfigError(f"--limit must be at least 1, got {self.limit}")
        if self.seed is not None and self.seed < 0:
            raise ConfigError(f"--seed must be 0 or more, got {self.seed}")
        if self.serve and self.spawn:
            raise ConfigError("--serve and --spawn: choose one viewer")
        served = {"--bind": self.bind != "127.0.0.1", "--port": self.port is not None}
        served["--grpc-port"] = self.grpc_port is not None
        given = [name for name, set_ in served.items() if set_]
        if given and not self.serve:
            raise ConfigError(f"{given[0]} goes with --serve")
        return self

    @property
    def output(self) -> Path:
        if self.file is None:
            raise ConfigError("no recording given")
        return self.out or self.file.with_suffix(".rrd")
