"""Progress bars: a rich bar on a terminal, a plain line every few seconds in a log."""

from __future__ import annotations

import contextlib
import os
import sys
import time
from collections.abc import Iterator
from typing import Any

from rich.progress import (
    BarColumn,
    MofNCompleteColumn,
    Progress,
    ProgressColumn,
    TextColumn,
    TimeRemainingColumn,
)

from cfdata.shell.console import console


def _interval() -> float:
    """``$CFDATA_PROGRESS_INTERVAL`` seconds (10 when unset or not a positive number)."""
    try:
        value = float(os.environ.get("CFDATA_PROGRESS_INTERVAL", "10"))
    except ValueError:
        return 10.0
    return value if value >= 0 and value == value else 10.0


class PlainProgress(Progress):
    """Progress for a log, not a terminal (``nohup``, a batch scheduler, a pipe): no bar, but
    one plain line per task on stderr every ``interval`` seconds (``$CFDATA_PROGRESS_INTERVAL``,
    default 10) and a last one when it stops after doing something."""

    def __init__(self, *columns: ProgressColumn, interval: float | None = None) -> None:
        super().__init__(*columns, console=console, disable=True)
        self.interval = interval if interval is not None else _interval()
        self._last = time.monotonic()

    def update(self, task_id: Any, **kwargs: Any) -> None:
        super().update(task_id, **kwargs)
        self._tick()

    def advance(self, task_id: Any, advance: float = 1) -> None:
        super().advance(task_id, advance)
        self._tick()

    def stop(self) -> None:
        super().stop()
        if any(task.completed for task in self.tasks):  # nothing for a refused command
            self.print_lines()

    def _tick(self) -> None:
        if time.monotonic() - self._last >= self.interval:
            self.print_lines()

    def print_lines(self) -> None:
        self._last = time.monotonic()
        for task in self.tasks:
            done = f"{task.completed:g}" + (f"/{task.total:g}" if task.total else "")
            extra = " ".join(str(v) for v in task.fields.values() if str(v).strip())
            line = f"{task.description}: {done}, {task.elapsed or 0.0:.0f} s {extra}".rstrip()
            print(line, file=sys.stderr, flush=True)


def progress_bar(*extra: ProgressColumn) -> Progress:
    """A bar with the task description, count and time left, then ``extra`` columns; when
    stderr is not a terminal, a plain line every 10 s instead (:class:`PlainProgress`)."""
    columns = (
        TextColumn("{task.description}"),
        BarColumn(),
        MofNCompleteColumn(),
        TimeRemainingColumn(),
        *extra,
    )
    if not console.is_terminal:
        return PlainProgress(*columns)
    return Progress(*columns, console=console)


class Advance:
    """``advance(n)`` moves a bar on by n; ``advance.start(total)`` sets a total learned late."""

    def __init__(self, bar: Progress, job: Any) -> None:
        self.bar = bar
        self.job = job

    def __call__(self, n: int) -> None:
        self.bar.advance(self.job, n)

    def start(self, total: int) -> None:
        self.bar.update(self.job, total=total)


@contextlib.contextmanager
def counter(description: str, total: int | None) -> Iterator[Advance]:
    """A progress bar over ``total`` items (None: not known yet, see :meth:`Advance.start`)."""
    with progress_bar() as bar:
        yield Advance(bar, bar.add_task(description, total=total))
