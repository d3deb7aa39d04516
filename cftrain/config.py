"""Typed configuration of ``cftrain sac``: the paper's SAC settings and the training variants."""

from __future__ import annotations

from dataclasses import asdict, dataclass, field
from enum import StrEnum
from pathlib import Path

from cfdata.errors import ConfigError
from cfdata.tasks import task_spec


class Variant(StrEnum):
    """The paper's training variants.

    ``no-intervene``: the task's fixed default start. ``intervene``: a new goal from space A at
    every reset. ``cf-intervene``: as ``intervene``, observations carrying the representation of
    a CF model fitted beforehand. ``causalcf-iter``: as ``cf-intervene``, the CF model refitted
    on triplets recorded with the current agent during training. ``transfer``: as
    ``cf-intervene`` with a CF model fitted on another task.
    """

    NO_INTERVENE = "no-intervene"
    INTERVENE = "intervene"
    CF_INTERVENE = "cf-intervene"
    CAUSALCF_ITER = "causalcf-iter"
    TRANSFER = "transfer"

    @property
    def uses_representation(self) -> bool:
        return self in (Variant.CF_INTERVENE, Variant.CAUSALCF_ITER, Variant.TRANSFER)

    @property
    def new_goal_every_reset(self) -> bool:
        return self is not Variant.NO_INTERVENE


class RepMode(StrEnum):
    """``constant``: the paper's single vector for every step. ``episode``: U inferred at every
    reset from a probing rollout of the episode's own start, which then restarts."""

    CONSTANT = "constant"
    EPISODE = "episode"


@dataclass(frozen=True)
class SACConfig:
    """The reference's SAC settings (stable-baselines 2 there, stable-baselines3 here)."""

    gamma: float = 0.95
    tau: float = 1e-3
    #: A fixed entropy coefficient (a float, so not learned), as in the reference.
    ent_coef: float = 1e-3
    learning_rate: float = 1e-4
    buffer_size: int = 1_000_000
    learning_starts: int = 1000
    batch_size: int = 256
    net_arch: tuple[int, ...] = (256, 256)
    train_freq: int = 1
    gradient_steps: int = 1


@dataclass(frozen=True)
class TrainConfig:
    """Everything that determines a training run."""

    task: str = "pushing"
    variant: Variant = Variant.INTERVENE
    #: Environment steps in all (the paper: 7M).
    steps: int = 7_000_000
    seed: int = 0
    sac: SACConfig = field(default_factory=SACConfig)
    #: A ``cfmodels fit`` output folder (the variants that use a representation).
    cf_model: Path | None = None
    rep_mode: RepMode = RepMode.CONSTANT
    #: causalcf-iter: first refit after this many steps, then every ``iter_every``.
    iter_start: int = 1_500_000
    iter_every: int = 500_000
    #: causalcf-iter: triplets recorded with the current agent, and epochs of each refit.
    iter_triplets: int = 40
    iter_epochs: int = 5
    checkpoint_every: int = 100_000
    save_replay_buffer: bool = False
    #: torch threads (1: the environment shares the cores; more made SAC far slower here).
    threads: int = 1
    device: str = "auto"

    def validate(self) -> TrainConfig:
        task_spec(self.task)
        if self.steps < 1 or self.checkpoint_every < 1:
            raise ConfigError("steps and checkpoint interval must be at least 1")
        if self.variant.uses_representation and self.cf_model is None:
            raise ConfigError(f"variant {self.variant.value} needs --cf-model DIR")
        if not self.variant.uses_representation and self.cf_model is not None:
            raise ConfigError(f"variant {self.variant.value} takes no --cf-model")
        if self.iter_every < 1 or self.iter_start < 0 or self.iter_triplets < 2:
            raise ConfigError("need --iter-every >= 1, --iter-start >= 0, --iter-triplets >= 2")
        return self

    def to_json(self) -> dict:
        data = asdict(self)
        data["cf_model"] = str(self.cf_model) if self.cf_model else None
        data["sac"]["net_arch"] = list(self.sac.net_arch)
        return data
