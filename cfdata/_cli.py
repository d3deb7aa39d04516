"""What the three command-line tools share: one-line errors and the progress bar."""

from __future__ import annotations

from typing import Annotated

import typer
from rich.console import Console
from rich.progress import (
    BarColumn,
    MofNCompleteColumn,
    Progress,
    ProgressColumn,
    TextColumn,
    TimeRemainingColumn,
)

from cfdata.errors import CfdataError

console = Console(stderr=True)

# Options of the two Rerun views (`cfdata view`, `cfmodels viz`).
Triplets = Annotated[
    str | None,
    typer.Option(help="positions to show, e.g. 0,3,7 or 2-5 (episodes of a plain recording)"),
]
Limit = Annotated[int, typer.Option(help="without --triplets: how many to show")]
PickSeed = Annotated[
    int | None, typer.Option(help="without --triplets: draw --limit at random with this seed")
]
Spawn = Annotated[bool, typer.Option(help="open the Rerun viewer on the file")]


def fail(exc: CfdataError) -> typer.Exit:
    """Print ``error: <message>`` on one line; the caller raises the returned exit (code 2)."""
    console.print(f"[red]error:[/red] {exc}", highlight=False, soft_wrap=True)
    return typer.Exit(code=2)


def progress_bar(*extra: ProgressColumn) -> Progress:
    """A bar with the task description, count and time left, then ``extra`` columns; silent
    when stderr is not a terminal."""
    columns = (
        TextColumn("{task.description}"),
        BarColumn(),
        MofNCompleteColumn(),
        TimeRemainingColumn(),
        *extra,
    )
    return Progress(*columns, console=console, disable=not console.is_terminal)
