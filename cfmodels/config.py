"""Typed configuration of the CF model and of ``cfmodels fit``, with the two presets."""

from __future__ import annotations

from dataclasses import asdict, dataclass, field, fields, replace
from enum import StrEnum

from cfdata.errors import ConfigError


class Stability(StrEnum):
    """``gate``: the reference's unsupervised stability head gating every predicted delta.
    ``none``: no stability head."""

    GATE = "gate"
    NONE = "none"


@dataclass(frozen=True)
class ModelConfig:
    """Architecture of the CoPhy-style CF model (sizes per object token)."""

    #: H: width of the interaction networks, the GRUs and of U per object.
    hidden: int = 32
    stability: Stability = Stability.GATE
    #: Work in z-units from training statistics (else the raw normalised observation).
    normalise: bool = False
    #: Predict only the dims that move in the training data (else all, constants included).
    moving_only: bool = False


@dataclass(frozen=True)
class LossConfig:
    """The training objective; none of its terms sees the confounder values."""

    #: ``all``: MSE over every dim / D (the paper). ``moving``: mean over the moving dims.
    dims: str = "all"
    #: Weight of reconstructing B from A and U (the rollout run from A instead of C).
    reconstruct_b: float = 0.0
    #: Weight of InfoNCE between U(AB) and U(CD): the factual and counterfactual windows of a
    #: triplet share their confounders, other triplets in the batch are the negatives.
    contrastive: float = 0.0
    #: InfoNCE temperature.
    temperature: float = 0.1


@dataclass(frozen=True)
class FitConfig:
    """Everything that determines a fit. The same config and data give the same model."""

    preset: str = "default"
    model: ModelConfig = field(default_factory=ModelConfig)
    loss: LossConfig = field(default_factory=LossConfig)
    epochs: int = 40
    batch_size: int = 64
    lr: float = 1e-3
    seed: int = 0
    #: Fraction of the (non-held-out) triplets used for validation, drawn at random.
    val_fraction: float = 0.15
    #: Confounder whose highest values are held out of training (``auto``: the first one
    #: recorded, ``none``: no held-out split).
    holdout: str = "auto"
    #: Fraction of the triplets (those with the highest ``holdout`` values) held out.
    holdout_fraction: float = 0.1
    device: str = "auto"

    def validate(self) -> FitConfig:
        if self.epochs < 1 or self.batch_size < 1:
            raise ConfigError("epochs and batch size must be at least 1")
        if not 0 < self.val_fraction < 1 or not 0 <= self.holdout_fraction < 1:
            raise ConfigError("val fraction must be in (0, 1) and holdout fraction in [0, 1)")
        if self.lr <= 0:
            raise ConfigError(f"learning rate must be positive, got {self.lr}")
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


def preset(name: str, **overrides) -> FitConfig:
    """A preset with some top-level fields replaced (``epochs``, ``seed``, ...)."""
    if name not in PRESETS:
        raise ConfigError(f"unknown preset {name!r}; known: {', '.join(PRESETS)}")
    known = {f.name for f in fields(FitConfig)}
    bad = set(overrides) - known
    if bad:
        raise ConfigError(f"unknown fit options {sorted(bad)}")
    return replace(PRESETS[name], **overrides).validate()
