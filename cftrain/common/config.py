"""Typed configuration of ``cftrain sac``: the paper's SAC settings and the training variants."""

from __future__ import annotations

import math
from dataclasses import asdict, dataclass, fields
from enum import StrEnum
from pathlib import Path
from typing import TYPE_CHECKING

from cfdata.base.errors import ConfigError
from cfdata.base.options import DEVICES, option
from cfdata.data.targets import labelled
from cfdata.data.tasks import TASK_NAMES, task_spec
from cfdata.sim.ranges import ConfounderRange, parse_ranges, ranges_option
from cftrain.common import representations
from cftrain.common.residual_forms import RESIDUAL_ALPHA, RESIDUAL_ALPHA_MAX, RESIDUAL_FORMS

if TYPE_CHECKING:
    from cftrain.common.representations.base import Representation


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

    @property
    def default_rep_mode(self) -> str:
        """The representation arm a run of this variant has unless ``--rep-mode`` says."""
        return "constant" if self.uses_representation else "none"


@dataclass(frozen=True)
class SACConfig:
    """The reference's SAC settings (stable-baselines 2 there, stable-baselines3 here)."""

    gamma: float = option(0.95, "discount")
    tau: float = option(1e-3, "target network update rate")
    ent_coef: float = option(
        1e-3, "entropy coefficient: fixed, as in the reference, or the start of a learned one"
    )
    target_entropy: float | None = option(
        None,
        "learn the entropy coefficient, from --ent-coef, towards this entropy of the policy "
        "(None: --ent-coef fixed)",
    )
    learning_rate: float = option(1e-4, "learning rate")
    buffer_size: int = option(1_000_000, "replay buffer size")
    learning_starts: int = option(
        1000, "steps of uniform-random actions before learning starts (not in a residual run)"
    )
    batch_size: int = option(256, "SAC batch size")
    net_arch: tuple[int, ...] = option((256, 256), "hidden layers of actor and critics")
    train_freq: int = option(1, "steps between updates")
    gradient_steps: int = option(1, "gradient steps per update")

    def validate(self) -> SACConfig:

        checks = {
            "--gamma must be in (0, 1]": 0 < self.gamma <= 1,
            "--tau must be in (0, 1]": 0 < self.tau <= 1,
            "--ent-coef must be finite and 0 or more": math.isfinite(self.ent_coef)
            and self.ent_coef >= 0,
            "--target-entropy needs a finite target and --ent-coef above 0": self.target_entropy
            is None
            or (math.isfinite(self.target_entropy) and self.ent_coef > 0),
            "--learning-rate must be finite and positive": math.isfinite(self.learning_rate)
            and self.learning_rate > 0,
            "--batch-size must be at least 1": self.batch_size >= 1,
            "--buffer-size must be at least --batch-size": self.buffer_size >= self.batch_size,
            "--learning-starts must be 0 or more": self.learning_starts >= 0,
            "--train-freq and --gradient-steps must be at least 1": self.train_freq >= 1
            and self.gradient_steps >= 1,
            "--net-arch needs positive widths": bool(self.net_arch)
            and all(w >= 1 for w in self.net_arch),
        }
        for message, ok in checks.items():
            if not ok:
                raise ConfigError(message)
        return self


#: Fields :meth:`TrainConfig.from_json` rebuilds from their JSON form.
_PARSED = ("sac", "variant", "rep_mode", "cf_model", "confounder_range", "heldout_corner")


@dataclass(frozen=True)
class TrainConfig:
    """Everything that determines a training run."""

    task: str = option("pushing", "the task", choices=TASK_NAMES)
    variant: Variant = option(Variant.INTERVENE, "training variant")
    steps: int = option(7_000_000, "environment steps in all (the paper: 7M)")
    seed: int = option(0, "seed of SAC and the environment")
    sac: SACConfig = option(factory=SACConfig)
    cf_model: Path | None = option(
        None, "a `cfmodels fit` folder (cf-intervene, causalcf-iter, transfer)"
    )
    rep_mode: str | None = option(
        None,
        representations.help_text(),
        parse=lambda v: None if v == "default" else representations.canonical(v),
        text="default",
        choices=("default", *representations.names()),
    )
    confounder_range: tuple[ConfounderRange, ...] = ranges_option(
        "confounders drawn per training episode from this range, e.g. block_mass=0.015:0.4 "
        "(repeat the option); none: the task's defaults every episode"
    )
    heldout_corner: tuple[ConfounderRange, ...] = ranges_option(
        "a corner of the ranges never trained on: episodes whose confounders all lie in these "
        "ranges are redrawn, e.g. block_mass=0.3:0.4,floor_friction=1.0:1.2"
    )
    residual: bool = option(
        False,
        "warm start: the agent is a residual over the pretrained actor (--residual-form), "
        "its mean starting at zero",
    )
    residual_alpha: float | None = option(
        None,
        "alpha, the scale of the residual (default: 1 for --residual-form substep, 3 for torque, "
        "0.3 for target)",
    )
    residual_form: str = option(
        "substep",
        "how the residual acts: substep (alpha r caps added to the controller's clipped torque at "
        "every simulation sub-step), torque (the earlier once-a-step form: through the joint "
        "target, on the step's first sub-step) or target (clip(pretrained(o) + alpha r): moves "
        "joint targets the saturated controller mostly ignores)",
        choices=RESIDUAL_FORMS,
    )
    residual_log_std: float | None = option(
        -3.0,
        "a residual run's initial log std of r before tanh: its exploration noise starts near "
        "e^x of full scale (None in runs made before it was stored: SB3's own, about 1)",
    )
    residual_warmup: int | None = option(
        5000,
        "a residual run's first steps, in which only the critic learns, on the actor's own "
        "transitions (r = 0 plus that noise; SB3's uniform-random first steps and "
        "--learning-starts are not used; None in runs made before it was stored)",
    )
    residual_anchor: float = option(
        0.0,
        "a residual run's policy held near the actor: its loss gains this times the batch mean "
        "of ||mu(s)||^2, mu its mean r before tanh (0: not held)",
    )
    score_every: int = option(
        0,
        "every N steps (and before the first update), the deterministic policy scored on "
        "--score-episodes fixed episodes of the training distribution, with the manipulation "
        "check and the std of r: RUN/scores.csv and TensorBoard (0: never)",
    )
    score_episodes: int = option(5, "episodes of each periodic score (--score-every)")
    episode_steps: int = option(834, "steps per training episode (834: CausalWorld's 10 s)")
    iter_start: int = option(1_500_000, "causalcf-iter: steps before the first refit")
    iter_every: int = option(500_000, "causalcf-iter: steps between refits")
    iter_triplets: int = option(40, "causalcf-iter: triplets recorded with the agent per refit")
    iter_epochs: int = option(5, "causalcf-iter: epochs of each refit")
    checkpoint_every: int = option(100_000, "steps between checkpoints")
    save_replay_buffer: bool = option(False, "store the replay buffer with checkpoints")
    threads: int = option(1, "torch threads (1: the environment shares the cores)")
    device: str = option("auto", "torch device", choices=DEVICES)
    tensorboard: bool = option(
        False, "also write SB3's training scalars for TensorBoard to RUN/tensorboard"
    )

    def __post_init__(self) -> None:
        if self.rep_mode is None:
            object.__setattr__(self, "rep_mode", self.variant.default_rep_mode)
        if self.residual_alpha is None and self.residual_form in RESIDUAL_ALPHA:
            object.__setattr__(self, "residual_alpha", RESIDUAL_ALPHA[self.residual_form])

    @property
    def arm(self) -> Representation:
        """The representation arm of ``rep_mode`` (:mod:`cftrain.common.representations`)."""
        return representations.get(self.rep_mode)

    def validate(self) -> TrainConfig:
        task_spec(self.task)
        arm = self.arm
        if self.variant.uses_representation != arm.needs_cf_model:
            kind = "needs" if arm.needs_cf_model else "takes no"
            raise ConfigError(
                f"--rep-mode {arm.name} {kind} a CF model; it goes with "
                + (
                    "cf-intervene, causalcf-iter or transfer"
                    if arm.needs_cf_model
                    else "intervene or no-intervene"
                )
            )
        if arm.needs_confounder_range and not self.confounder_range:
            raise ConfigError(
                f"--rep-mode {arm.name} needs confounders that vary: --confounder-range"
            )
        ranged = {r.target for r in self.confounder_range}
        if any(r.target not in ranged for r in self.heldout_corner):
            raise ConfigError("--heldout-corner names a confounder without --confounder-range")
        self._validate_residual()
        if self.seed < 0 or self.threads < 1:
            raise ConfigError("--seed must be 0 or more and --threads at least 1")
        if self.score_every < 0 or self.score_episodes < 1:
            raise ConfigError("need --score-every >= 0 and --score-episodes >= 1")
        self.sac.validate()
        if self.steps < 1 or self.checkpoint_every < 1:
            raise ConfigError("steps and checkpoint interval must be at least 1")
        if self.checkpoint_every % self.sac.train_freq:
            raise ConfigError(
                f"--checkpoint-every {self.checkpoint_every} must be a multiple of --train-freq "
                f"{self.sac.train_freq}: a checkpoint falls where SB3 trains, so that a resume "
                "continues exactly"
            )
        if self.variant.uses_representation and self.cf_model is None:
            raise ConfigError(f"variant {self.variant.value} needs --cf-model DIR")
        if not self.variant.uses_representation and self.cf_model is not None:
            raise ConfigError(f"variant {self.variant.value} takes no --cf-model")
        if self.iter_every < 1 or self.iter_start < 0 or self.iter_triplets < 2:
            raise ConfigError("need --iter-every >= 1, --iter-start >= 0, --iter-triplets >= 2")
        return self

    def _validate_residual(self) -> None:
        """The residual's form, scale, noise, warm-up and anchor (and the episode length)."""
        if self.residual_form not in RESIDUAL_FORMS:
            raise ConfigError(f"--residual-form is one of {', '.join(RESIDUAL_FORMS)}")
        most = RESIDUAL_ALPHA_MAX[self.residual_form]
        if not 0 < self.residual_alpha <= most or not 1 <= self.episode_steps <= 834:
            raise ConfigError(
                f"need 0 < --residual-alpha <= {most:g} (--residual-form {self.residual_form}) "
                "and 1 <= --episode-steps <= 834"
            )
        if (self.residual_warmup or 0) < 0:
            raise ConfigError("--residual-warmup must be 0 or more")
        if not (math.isfinite(self.residual_anchor) and self.residual_anchor >= 0):
            raise ConfigError("--residual-anchor must be finite and 0 or more")
        if self.residual_log_std is not None and not -20 <= self.residual_log_std <= 2:
            raise ConfigError("--residual-log-std must be in [-20, 2] (SB3's clamp of log std)")
        if (
            self.variant is Variant.CAUSALCF_ITER
            and self.residual
            and self.residual_form == "substep"
        ):
            raise ConfigError(
                "causalcf-iter records its agent's actions, and the substep residual acts below "
                "them: use --residual-form torque or target with it"
            )

    def to_json(self) -> dict:
        data = asdict(self)
        data["cf_model"] = str(self.cf_model) if self.cf_model else None
        data["sac"]["net_arch"] = list(self.sac.net_arch)
        data["confounder_range"] = [str(r) for r in self.confounder_range]
        data["heldout_corner"] = [str(r) for r in self.heldout_corner]
        return data

    @classmethod
    def from_json(cls, data: dict) -> TrainConfig:
        """The config a run folder's ``config.json`` holds (older runs: the defaults of the
        fields they lack, but the residual form ``target``, the only one before the form was
        stored, and no residual noise or warm-up of their own, SB3's; a ``rep_mode`` of None:
        the variant's default)."""
        data = dict(data)
        data.setdefault("residual_form", "target")
        data.setdefault("residual_log_std", None)
        data.setdefault("residual_warmup", None)
        sac = dict(data.pop("sac"))
        sac["net_arch"] = tuple(sac["net_arch"])
        known = {f.name for f in fields(cls)}
        return cls(
            **{k: v for k, v in data.items() if k in known and k not in _PARSED},
            sac=SACConfig(**sac),
            variant=Variant(data["variant"]),
            rep_mode=representations.canonical(data["rep_mode"]) if data.get("rep_mode") else None,
            cf_model=Path(data["cf_model"]) if data.get("cf_model") else None,
            confounder_range=parse_ranges(data.get("confounder_range", [])),
            heldout_corner=parse_ranges(data.get("heldout_corner", [])),
        )

    def excluded(self, values: dict[str, tuple[float, ...]]) -> bool:
        """True for confounder values inside the held-out corner (never trained on): every
        value of each cornered target inside it (each block's mass in stacking2)."""
        return bool(self.heldout_corner) and all(
            r.contains(v[0]) for r in self.heldout_corner for v in labelled(values, r.target)
        )


PROTOCOLS = tuple(f"P{i}" for i in range(12))
#: CausalWorld's metric names and the short names of scores.json.
METRICS = {
    "full_integrated_fractional_success": "full_integrated",
    "last_fractional_success": "last",
    "last_integrated_fractional_success": "last_integrated",
}
DEFAULT_EPISODES = 200


@dataclass(frozen=True)
class EvalConfig:
    """What to evaluate, on which protocols, with how many episodes."""

    run: Path | None = option(None, "a `cftrain sac` run folder", cli=False)
    checkpoint: int | None = option(None, "checkpoint step (default: the latest)")
    actor: str | None = option(None, "evaluate `pretrained` (CausalWorld's actor) instead")
    task: str = option(
        "pushing", "task, with --actor (a run's own task otherwise)", choices=TASK_NAMES
    )
    protocols: tuple[str, ...] = option(PROTOCOLS, "comma-separated, e.g. P0,P5")
    episodes: int = option(DEFAULT_EPISODES, "episodes per protocol (the paper: 200)")
    seed: int = option(0, "seed of the pipeline and protocols")
    out: Path | None = option(None, "output folder (default: RUN/eval/step-N)")
    resume: bool = option(
        False, "continue an interrupted evaluation in the output folder (finished protocols kept)"
    )
    force: bool = option(False, "start over: replace an earlier evaluation in the output folder")
    ray: str | None = option(
        None, "run the protocols as Ray tasks: 'local', 'auto' (the running cluster) or HOST:PORT"
    )
    trust_pickle: bool = option(
        False,
        "let stable-baselines3 unpickle agent entries that cannot be rebuilt safely; this RUNS "
        "CODE FROM THE FILE",
    )

    def validate(self) -> EvalConfig:
        task_spec(self.task)
        unknown = [p for p in self.protocols if p not in PROTOCOLS]
        if unknown or not self.protocols:
            raise ConfigError(f"unknown protocols {unknown}; known: {', '.join(PROTOCOLS)}")
        if self.episodes < 1:
            raise ConfigError("--episodes must be at least 1")
        if self.seed < 0:
            raise ConfigError(f"--seed must be 0 or more, got {self.seed}")
        if (self.run is None) == (self.actor is None):
            raise ConfigError("give a run folder or --actor pretrained")
        if self.actor not in (None, "pretrained"):
            raise ConfigError(f"unknown actor {self.actor!r}; only 'pretrained'")
        return self
