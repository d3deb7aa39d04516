"""Typed configuration of the CF model and of ``cfmodels fit``, with the two presets."""

from __future__ import annotations

import math
from dataclasses import asdict, dataclass, fields, replace
from enum import StrEnum

from cfdata.base.errors import ConfigError
from cfdata.base.options import DEVICES, option

#: The presets of ``cfmodels fit --preset`` (:data:`PRESETS`).
PRESET_NAMES = ("paper", "default")


class Stability(StrEnum):
    """``gate``: the reference's unsupervised stability head gating every predicted delta.
    ``none``: no stability head."""

    GATE = "gate"
    NONE = "none"


@dataclass(frozen=True)
class ModelConfig:
    """Architecture of the CoPhy-style CF model (sizes per object token)."""

    hidden: int = option(32, "H: width of the interaction networks, the GRUs and U per object")
    stability: Stability = option(
        Stability.GATE, "gate: the reference's unsupervised stability head; none"
    )
    normalise: bool = option(False, "work in z-units from training statistics (else raw)")
    moving_only: bool = option(False, "predict only the dims that move in the training data")


@dataclass(frozen=True)
class LossConfig:
    """The training objective; none of its terms sees the confounder values."""

    dims: str = option("all", "loss over 'all' dims / D (the paper) or the 'moving' dims")
    reconstruct_b: float = option(0.0, "weight of reconstructing B from (A, U)")
    contrastive: float = option(
        0.0,
        "weight of InfoNCE between U(AB) and U(CD) (a triplet's two windows share their "
        "confounders; the batch's other triplets are the negatives)",
    )
    temperature: float = option(0.1, "InfoNCE temperature")


@dataclass(frozen=True)
class FitConfig:
    """Everything that determines a fit. The same config and data give the same model."""

    preset: str = option("default", "the model, objective and settings", choices=PRESET_NAMES)
    model: ModelConfig = option(factory=ModelConfig)
    loss: LossConfig = option(factory=LossConfig)
    epochs: int = option(40, "epochs")
    batch_size: int = option(64, "triplets per batch")
    lr: float = option(1e-3, "Adam learning rate")
    seed: int = option(0, "seed of the split, initialisation and batch order")
    val_fraction: float = option(
        0.15,
        "validation fraction of the non-held-out triplets, drawn by group: triplets with "
        "bit-identical AB windows (paper mode) never straddle the split",
    )
    holdout: str = option(
        "auto",
        "confounder whose highest values are held out of training; auto (the first "
        "recorded) or none",
    )
    holdout_fraction: float = option(0.1, "fraction of the triplets held out")
    device: str = option("auto", "torch device", choices=DEVICES)

    def validate(self) -> FitConfig:
        if self.preset not in PRESETS:
            raise ConfigError(f"unknown preset {self.preset!r}; known: {', '.join(PRESETS)}")
        if self.model.hidden < 1 or self.seed < 0:
            raise ConfigError("--hidden must be at least 1 and --seed 0 or more")
        if self.epochs < 1 or self.batch_size < 1:
            raise ConfigError("epochs and batch size must be at least 1")
        if not 0 < self.val_fraction < 1 or not 0 <= self.holdout_fraction < 1:
            raise ConfigError("val fraction must be in (0, 1) and holdout fraction in [0, 1)")
        if self.lr <= 0:
            raise ConfigError(f"learning rate must be positive, got {self.lr}")

        weights = (self.loss.reconstruct_b, self.loss.contrastive)
        if not all(math.isfinite(w) and w >= 0 for w in weights):
            raise ConfigError("loss weights must be finite and 0 or more")
        if not (math.isfinite(self.loss.temperature) and self.loss.temperature > 0):
            raise ConfigError("--temperature must be finite and positive")
        if not math.isfinite(self.lr):
            raise ConfigError("--lr must be finite")
        if self.loss.dims not in ("all", "moving"):
            raise ConfigError(f"loss dims must be 'all' or 'moving', got {self.loss.dims!r}")
        return self

    def to_json(self) -> dict:
        return asdict(self)

    @classmethod
    def from_json(cls, data: dict) -> FitConfig:
        data = dict(data)
        model = dict(data.pop("model"))
        model["stability"] = Stability(model["stability"])
        return cls(model=ModelConfig(**model), loss=LossConfig(**data.pop("loss")), **data)


#: The paper's model and objective: H = 32, MSE over all 56 dims / 56, Adam 1e-3, raw inputs,
#: the unsupervised stability gate.
PAPER = FitConfig(
    preset="paper",
    model=ModelConfig(hidden=32, stability=Stability.GATE, normalise=False, moving_only=False),
    loss=LossConfig(dims="all"),
)

#: This toolkit's design: H = 64, z-scored inputs, deltas and loss on the moving dims only, no
#: stability head, reconstruction of B from (A, U) and InfoNCE between U(AB) and U(CD).
DEFAULT = FitConfig(
    preset="default",
    model=ModelConfig(hidden=64, stability=Stability.NONE, normalise=True, moving_only=True),
    loss=LossConfig(dims="moving", reconstruct_b=1.0, contrastive=1.0),
)

PRESETS = {"paper": PAPER, "default": DEFAULT}
assert tuple(PRESETS) == PRESET_NAMES


def preset(name: str, **overrides) -> FitConfig:
    """A preset with some top-level fields replaced (``epochs``, ``seed``, ...)."""
    if name not in PRESETS:
        raise ConfigError(f"unknown preset {name!r}; known: {', '.join(PRESETS)}")
    known = {f.name for f in fields(FitConfig)}
    bad = set(overrides) - known
    if bad:
        raise ConfigError(f"unknown fit options {sorted(bad)}")
    return replace(PRESETS[name], **overrides).validate()
