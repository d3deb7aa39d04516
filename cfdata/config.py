"""Typed configuration of ``cfdata record``."""

from __future__ import annotations

from dataclasses import asdict, dataclass
from enum import StrEnum
from pathlib import Path

from cfdata.errors import ConfigError
from cfdata.interventions import Space, Target
from cfdata.tasks import task_spec


class Mode(StrEnum):
    """``counterfactual``: CoPhy triplets done right. ``paper``: the reference code's data
    generation. ``plain``: ordinary full episodes."""

    COUNTERFACTUAL = "counterfactual"
    PAPER = "paper"
    PLAIN = "plain"


class Factual(StrEnum):
    """Start of the factual episode A: ``sampled`` goal (block at the task default),
    ``sampled-all`` (goal and block pose), or ``canonical`` (the task's default start and goal for
    every triplet, so the confounders are the only source of variation in AB)."""

    SAMPLED = "sampled"
    SAMPLED_ALL = "sampled-all"
    CANONICAL = "canonical"


DEFAULT_CONFOUNDERS = (Target.BLOCK_MASS, Target.FLOOR_FRICTION)


@dataclass(frozen=True)
class RecordConfig:
    """Everything that determines a recording. The same config records the same data."""

    task: str = "pushing"
    mode: Mode = Mode.COUNTERFACTUAL
    #: Triplets (counterfactual, paper) or episodes (plain).
    count: int = 10
    #: T: observations in AB (A first); D holds the T-1 that follow C.
    horizon: int = 30
    actor: str = "pretrained"
    #: Latched per triplet (counterfactual), per epoch (paper: block mass), per episode (plain).
    confounders: tuple[Target, ...] = DEFAULT_CONFOUNDERS
    #: The do-intervention turning A into C; in plain mode an intervention at every reset.
    intervene: Target | None = Target.GOAL_POSE
    #: Space the confounders are drawn from.
    space: Space = Space.A
    #: Space the do-intervention and sampled factual starts are drawn from (the task's space).
    intervene_space: Space = Space.A
    factual: Factual = Factual.SAMPLED
    seed: int = 0
    workers: int = 1
    out: Path = Path("recordings/counterfactual.mcap")
    #: Plain mode: steps per episode (834 = one 10 s episode at skip_frame 3).
    episode_steps: int = 834
    #: Paper mode: triplets per "epoch" sharing one block mass (the reference's 40 iterations).
    paper_epoch: int = 40
    #: Draws of a sampled intervention before giving up when CausalWorld refuses them.
    max_attempts: int = 20

    def validate(self) -> RecordConfig:
        task_spec(self.task)
        if self.count < 1:
            raise ConfigError(f"--count must be at least 1, got {self.count}")
        if self.horizon < 2:
            raise ConfigError(f"--horizon must be at least 2, got {self.horizon}")
        if self.workers < 1:
            raise ConfigError(f"--workers must be at least 1, got {self.workers}")
        if self.mode is Mode.PLAIN and self.episode_steps < 1:
            raise ConfigError("--episode-steps must be at least 1")
        if self.mode is not Mode.PLAIN and self.intervene is None:
            raise ConfigError(f"{self.mode} mode needs an --intervene target")
        if self.mode is Mode.COUNTERFACTUAL and self.intervene in self.confounders:
            raise ConfigError(
                f"{self.intervene} cannot be both a confounder and the do-intervention"
            )
        if self.out.suffix != ".mcap":
            raise ConfigError(f"--out must end in .mcap, got {self.out}")
        return self

    def to_json(self) -> dict:
        d = asdict(self)
        d["out"] = str(self.out)
        d["confounders"] = [t.value for t in self.confounders]
        d["intervene"] = self.intervene.value if self.intervene else None
        return {k: (v.value if isinstance(v, StrEnum) else v) for k, v in d.items()}
