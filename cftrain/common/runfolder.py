"""The run folder of ``cftrain sac``: config, checkpoints, monitor CSV, training curve.

::

    RUN/config.json                 the TrainConfig
    RUN/monitor.csv                 one row per episode (return, length, time, fractional success)
    RUN/scores.csv                  the deterministic policy's periodic scores (--score-every)
    RUN/tensorboard/SAC_1/          SB3's scalars (--tensorboard); a resume appends to it
    RUN/curve.png                   mean fractional success over 100 episodes against steps
    RUN/checkpoints/step-000100000/ sac.zip, rep.npy (the representation active then),
                                    replay.pkl (with --save-replay-buffer), cf/ (causalcf-iter)
    RUN/checkpoints/latest.json     {"step": N, "dir": "step-..."}, written last
    RUN/iterations/iter-K.mcap      triplets recorded with the agent (causalcf-iter)
    RUN/iterations/history.json     one entry per refit: step, files, CF-model metrics
    RUN/cf/iter-K/                  the refitted CF model
    RUN.replaced-N/                 a run that ``--force`` replaced, moved aside whole
"""

from __future__ import annotations

import contextlib
import csv
import json
from dataclasses import dataclass
from pathlib import Path

from cfdata.base import atomic
from cfdata.base.errors import CfdataError, ConfigError
from cfdata.base.outputs import move_aside

MONITOR = "monitor.csv"
SCORES = "scores.csv"


@dataclass(frozen=True)
class RunFolder:
    root: Path

    @property
    def config(self) -> Path:
        return self.root / "config.json"

    @property
    def monitor(self) -> Path:
        return self.root / MONITOR

    @property
    def scores(self) -> Path:
        return self.root / SCORES

    @property
    def tensorboard(self) -> Path:
        return self.root / "tensorboard"

    @property
    def checkpoints(self) -> Path:
        return self.root / "checkpoints"

    @property
    def iterations(self) -> Path:
        return self.root / "iterations"

    def checkpoint(self, step: int) -> Path:
        return self.checkpoints / f"step-{step:09d}"

    def latest(self) -> tuple[int, Path] | None:
        """The last finished checkpoint, or None."""
        path = self.checkpoints / "latest.json"
        if not path.is_file():
            return None
        try:
            data = json.loads(path.read_text())
            step = int(data["step"])
            name = str(data["dir"])
        except (OSError, ValueError, KeyError, TypeError) as exc:  # UnicodeDecodeError too
            raise ConfigError(
                f"{path}: not a readable checkpoint index ({type(exc).__name__}); the run's "
                f"checkpoints are the step-* folders beside it"
            ) from None
        if Path(name).name != name or not name.startswith("step-"):
            raise ConfigError(f"{path}: names {name!r}, not a checkpoint folder of this run")
        return step, self.checkpoints / name

    def mark_latest(self, step: int) -> None:
        latest = {"step": step, "dir": self.checkpoint(step).name}
        atomic.write_text(self.checkpoints / "latest.json", json.dumps(latest))

    def check(self, config: dict, resume: bool, force: bool) -> None:
        """Refuse to mix runs, writing nothing: a folder holding another run needs --force,
        resuming needs the same config (steps may grow)."""
        if self.config.exists() and not force:
            try:
                saved = json.loads(self.config.read_text())
            except (OSError, ValueError) as exc:
                raise ConfigError(f"{self.config}: unreadable ({type(exc).__name__})") from None
            if not resume:
                raise ConfigError(
                    f"{self.root} already holds a run; pass --resume to continue it or --force "
                    "to start over"
                )
            if fixed_fields(saved) != fixed_fields(config):
                raise ConfigError(f"{self.root} holds a different run (its config differs)")
        elif resume:
            raise ConfigError(f"{self.root}: nothing to resume (no config.json)")

    def prepare(self, config: dict, resume: bool, force: bool) -> None:
        """:meth:`check`, then the run's config written (a run ``--force`` replaces moved
        aside first)."""
        self.check(config, resume, force)
        if force and self.root.exists() and any(self.root.iterdir()):
            self.move_aside()
        self.root.mkdir(parents=True, exist_ok=True)
        atomic.write_text(self.config, json.dumps(config, indent=2))  # whole or not at all

    def move_aside(self) -> Path:
        """``--force``: the run it replaces moves to ``RUN.replaced-N``
        (:func:`cfdata.base.outputs.move_aside`)."""
        return move_aside(self.root)

    def truncate_monitor(self, step: int) -> None:
        """Drop the episodes that ended after checkpoint ``step`` (a killed run wrote them)."""
        if not self.monitor.is_file():
            return
        lines = self.monitor.read_text().splitlines(keepends=True)
        head = lines[:2]
        rows = lines[2:]
        kept = []
        total = 0
        for line in rows:
            total += int(float(next(csv.reader([line]))[1]))
            if total > step:
                break
            kept.append(line)
        atomic.write_text(self.monitor, "".join(head + kept))

    def truncate_scores(self, step: int) -> None:
        """Drop the periodic scores taken after checkpoint ``step`` (a killed run wrote them;
        -1: every row, for a run that starts afresh)."""
        if not self.scores.is_file():
            return
        lines = self.scores.read_text().splitlines(keepends=True)
        kept = [x for x in lines[1:] if int(next(csv.reader([x]))[0]) <= step]
        atomic.write_text(self.scores, "".join(lines[:1] + kept))


#: Config fields a resumed run may change: how far it goes, where it runs, what it logs.
_FREE = ("steps", "device", "tensorboard", "score_every", "score_episodes")


def fixed_fields(config: dict) -> dict:
    """The config fields a resumed run must share with the original (all but steps and where
    it runs or logs), read as :meth:`cftrain.common.config.TrainConfig.from_json` reads them (a
    run written before a field was stored has that field's value for such runs)."""
    from cftrain.common.config import TrainConfig  # the config's own reading of older runs

    with contextlib.suppress(CfdataError, KeyError, TypeError, ValueError):
        config = TrainConfig.from_json(config).to_json()  # else: compared as it is
    return {k: v for k, v in config.items() if k not in _FREE}
