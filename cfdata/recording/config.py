"""Typed configuration of ``cfdata record``: each field's default and help live here only."""

from __future__ import annotations

from dataclasses import asdict, dataclass
from enum import StrEnum
from pathlib import Path
from typing import TYPE_CHECKING

from cfdata.base.errors import ConfigError
from cfdata.base.options import option
from cfdata.data.targets import Space, Target, parse_targets
from cfdata.data.tasks import TASK_NAMES, TASKS, task_spec
from cfdata.datasets.remote import SCHEMES, is_uri
from cfdata.recording import modes
from cfdata.sim.ranges import ConfounderRange, ranges_option

if TYPE_CHECKING:
    from cfdata.recording.modes.base import RecordingMode


class Factual(StrEnum):
    """Start of the factual episode A: ``sampled`` goal (block at the task default),
    ``sampled-all`` (goal and block pose), or ``canonical`` (the task's default start and goal for
    every triplet, so the confounders are the only source of variation in AB)."""

    SAMPLED = "sampled"
    SAMPLED_ALL = "sampled-all"
    CANONICAL = "canonical"

    @property
    def start_targets(self) -> tuple[Target, ...]:
        """What is drawn anew at A's start (besides the latched confounders)."""
        return {
            Factual.CANONICAL: (),
            Factual.SAMPLED: (Target.GOAL_POSE,),
            Factual.SAMPLED_ALL: (Target.GOAL_POSE, Target.BLOCK_POSE),
        }[self]


#: One 10 s episode at skip_frame 3.
EPISODE_STEPS = 834


def parse_confounders(text: str) -> tuple[Target, ...] | None:
    """``default`` (None: the mode's), ``none`` or comma-separated targets."""
    if text == "default":
        return None
    return () if text == "none" else tuple(parse_targets(text))


#: ``--intervene none``: no do-intervention (plain mode only; a triplet needs one): every plain
#: episode starts from CausalWorld's default start.
NO_INTERVENTION = "none"
#: The do-intervention of every mode unless one is given (in plain mode, at every reset: the
#: paper's training, "goal intervention every reset").
DEFAULT_INTERVENTION = Target.GOAL_POSE


def parse_intervention(text: str) -> Target | str | None:
    """``default`` (None: :data:`DEFAULT_INTERVENTION`), ``none`` (:data:`NO_INTERVENTION`) or one
    target."""
    if text == "default":
        return None
    if text == NO_INTERVENTION:
        return NO_INTERVENTION
    targets = parse_targets(text)
    if len(targets) != 1:
        raise ConfigError(f"--intervene takes one target, got {text!r}")
    return targets[0]


@dataclass(frozen=True)
class RecordConfig:
    """Everything that determines a recording. The same config records the same data."""

    task: str = option("pushing", "the task", choices=TASK_NAMES)
    mode: str = option(
        "counterfactual",
        "the recording mode: " + modes.help_text(),
        choices=tuple(modes.names()),
    )
    count: int = option(10, "triplets, or episodes in plain mode")
    horizon: int = option(30, "T: observations in AB (A first); D holds the T-1 that follow C")
    actor: str = option("pretrained", "pretrained, random or an SB3 .zip")
    trust_pickle: bool = option(
        False,
        "with --actor FILE.zip: let stable-baselines3 unpickle the entries that cannot be "
        "rebuilt safely; this RUNS CODE FROM THE FILE",
    )
    confounders: tuple[Target, ...] | None = option(
        None,
        "comma-separated targets latched per triplet (counterfactual) or per episode (plain); "
        "'default': block_mass,floor_friction in counterfactual mode, none otherwise",
        parse=parse_confounders,
        text="default",
    )
    intervene: Target | str | None = option(
        None,
        "the do-intervention turning A into C (goal_pose, block_pose, ...); in plain mode one "
        "drawn at every reset from --intervene-space, seeded per episode. 'default': goal_pose; "
        "'none' (plain mode only): CausalWorld's default start at every reset",
        parse=parse_intervention,
        text="default",
        choices=("default", "none", *(t.value for t in Target)),
    )
    space: Space = option(Space.A, "space the confounders are drawn from: A, B or AB")
    confounder_range: tuple[ConfounderRange, ...] = ranges_option(
        "an explicit range for one confounder, e.g. block_mass=0.015:0.4 (repeat the option, "
        "or separate ranges by commas); values outside spaces A and B only through a range"
    )
    intervene_space: Space = option(
        Space.A, "space of do-interventions and sampled factual starts (the task's space)"
    )
    factual: Factual = option(Factual.SAMPLED, "start of A: sampled, sampled-all or canonical")
    seed: int = option(0, "run seed (0 or more); item i is seeded from (seed, i) alone")
    workers: int = option(1, "processes, one shard file each")
    out: Path = option(Path("recordings/counterfactual.mcap"), "output .mcap")
    episode_steps: int = option(EPISODE_STEPS, "plain mode: steps per episode")
    paper_epoch: int = option(40, "paper mode: triplets sharing one block mass (an 'epoch')")
    max_attempts: int = option(20, "draws of an intervention before giving up on refusals")
    ray: str | None = option(
        None,
        "run the shards (--workers) as Ray tasks: 'local', 'auto' (the running cluster) or "
        "HOST:PORT",
    )
    start_time: float | None = option(
        None,
        "Unix time (s) the log times start from (default: now); a recording is deterministic "
        "apart from it",
    )
    upload: str | None = option(
        None,
        "also copy each finished shard (by the worker that wrote it) and the manifest to this "
        "folder on a pyarrow.fs filesystem: s3://, gs://, abfs://, hdfs:// or file://",
    )

    def __post_init__(self) -> None:
        mode = self.recording_mode
        spec = TASKS.get(self.task)
        if self.confounders is None:  # the mode's, those the task has an object for
            defaults = mode.default_confounders
            if spec is not None:
                defaults = tuple(t for t in defaults if spec.has_object_for(t))
            object.__setattr__(self, "confounders", defaults)
        else:  # targets given by their names
            object.__setattr__(self, "confounders", tuple(parse_targets(list(self.confounders))))
        if self.intervene is None:
            object.__setattr__(self, "intervene", DEFAULT_INTERVENTION)
        elif self.intervene != NO_INTERVENTION:  # a target given by its name
            object.__setattr__(self, "intervene", parse_intervention(str(self.intervene)))
        if self.intervene == NO_INTERVENTION and mode.needs_do_intervention:
            without = ", ".join(n for n in modes.names() if not modes.get(n).needs_do_intervention)
            raise ConfigError(
                f"--intervene none: a {mode.name} triplet needs a do-intervention "
                f"(goal_pose by default); no intervention is for {without} mode"
            )

    @property
    def recording_mode(self) -> RecordingMode:
        """The mode of ``mode`` (:mod:`cfdata.recording.modes`)."""
        return modes.get(self.mode)

    @property
    def do_target(self) -> Target | None:
        """The do-intervention's target (in plain mode the one drawn at every reset); None for
        ``--intervene none``."""
        return None if self.intervene == NO_INTERVENTION else Target(self.intervene)

    def validate(self) -> RecordConfig:
        spec = task_spec(self.task)
        wanted = {
            "--confounders": self.confounders,
            "--intervene": () if self.do_target is None else (self.do_target,),
            f"--factual {self.factual.value}": self.factual.start_targets,
        }
        for option_name, targets in wanted.items():
            missing = [t.value for t in targets if not spec.has_object_for(t)]
            if missing:
                raise ConfigError(
                    f"{option_name}: task {self.task} has no object for {', '.join(missing)}"
                )
        for name in ("count", "workers", "episode_steps", "paper_epoch", "max_attempts"):
            if getattr(self, name) < 1:
                raise ConfigError(f"--{name.replace('_', '-')} must be at least 1")
        if self.horizon < 2:
            raise ConfigError(f"--horizon must be at least 2, got {self.horizon}")
        if self.horizon > EPISODE_STEPS // 2:
            raise ConfigError(
                f"--horizon must be at most {EPISODE_STEPS // 2}: A and C both fit in an episode"
            )
        if self.workers > self.count:
            raise ConfigError(
                f"--workers {self.workers} is more than --count {self.count}: a shard would "
                "be empty"
            )
        if self.seed < 0:
            raise ConfigError(f"--seed must be 0 or more, got {self.seed}")
        if self.upload is not None and not is_uri(self.upload):
            raise ConfigError(f"--upload takes a URI ({', '.join(SCHEMES)}), got {self.upload!r}")
        if self.start_time is not None and not 0 <= self.start_time < 4e9:
            raise ConfigError(f"--start-time must be a Unix time in seconds, got {self.start_time}")
        if Space.RANGE in (self.space, self.intervene_space):
            raise ConfigError("give explicit ranges with --confounder-range, not --space range")
        self.recording_mode.check(self)
        if self.out.suffix != ".mcap":
            raise ConfigError(f"--out must end in .mcap, got {self.out}")
        return self

    def to_json(self) -> dict:
        d = asdict(self)
        d["out"] = str(self.out)
        d["confounders"] = [t.value for t in self.confounders]
        d["intervene"] = None if self.do_target is None else self.do_target.value
        d["confounder_range"] = [str(r) for r in self.confounder_range]
        return {k: (v.value if isinstance(v, StrEnum) else v) for k, v in d.items()}
