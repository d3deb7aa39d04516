"""The progress bar of ``cftrain sac``: steps, steps per second, recent success."""

from __future__ import annotations

import contextlib
import time
from collections.abc import Iterator

from cfdata import shell
from cftrain.common.config import TrainConfig
from cftrain.training.callbacks import Progress


@contextlib.contextmanager
def train_progress(cfg: TrainConfig) -> Iterator[Progress]:
    """``progress(steps_done, recent_success)`` driving one bar over ``cfg.steps``."""
    # rich: imported where used, not at start-up
    from rich.progress import TextColumn

    with shell.progress_bar(TextColumn("{task.fields[info]}")) as bar:
        job = bar.add_task(f"sac {cfg.variant.value}", total=cfg.steps, info="")
        first: list[tuple[int, float]] = []  # (steps, time) of the first report of this process

        def advance(done: int, success: float | None) -> None:
            now = time.monotonic()
            first[:] = first or [(done, now)]
            steps, since = first[0]
            speed = (done - steps) / (now - since) if now > since else 0.0
            recent = f"success(100) {success:.2f}" if success is not None else ""
            bar.update(job, completed=done, info=f"{speed:.0f} steps/s {recent}".rstrip())

        yield advance
