"""The config of ``cftrain sweep``: a grid of training runs (arms x seeds) read from TOML.

::

    out = "runs/sweep"          # the sweep folder: one `cftrain sac` run folder per trial
    seeds = [0, 1, 2]
    cpus_per_trial = 1          # Ray resources of each trial (and its torch threads)

    [base]                      # every trial: TrainConfig fields (`cftrain sac` options, with _)
    steps = 50000
    residual = true
    confounder_range = ["block_mass=0.015:0.4", "floor_friction=0.3:1.2"]
    [base.sac]
    learning_starts = 1000

    [arms.none]                 # an arm: the fields it changes; trial = ARM-sSEED
    variant = "intervene"
    [arms.oracle]
    variant = "intervene"
    rep_mode = "oracle"

    [eval]                      # optional: `cftrain eval` of each finished trial
    protocols = ["P0", "P4"]
    episodes = 2
    [eval_confounders]          # optional: `cftrain eval-confounders`
    protocols = ["corner@block_mass=0.3:0.4,floor_friction=1.0:1.2"]
    episodes = 20
    [primary]                   # optional: the contrast declared primary before the sweep runs
    arm = "oracle"
    baseline = "none"
    protocol = "corner"

Relative paths (``out``, ``cf_model``) are taken from the current folder, as on the command line.
"""

from __future__ import annotations

import json
import re
import tomllib
from dataclasses import dataclass, fields, replace
from pathlib import Path

from cfdata.base.errors import ConfigError
from cftrain.analysis.robustness import Contrast
from cftrain.common.config import EvalConfig, SACConfig, TrainConfig
from cftrain.evaluation.protocols import ConfounderEvalConfig, ConfounderProtocol

_TOP = {"out", "seeds", "cpus_per_trial", "base", "arms", "eval", "eval_confounders", "primary"}
_EVAL = {"protocols", "episodes", "seed", "steps"}
_ARM = re.compile(r"^[A-Za-z0-9_.]+$")  # ARM-sSEED must parse back (cftrain.analysis.robustness)


@dataclass(frozen=True)
class Trial:
    """One run of the grid: its folder name ``ARM-sSEED`` and its training config."""

    name: str
    arm: str
    seed: int
    config: TrainConfig


@dataclass(frozen=True)
class SweepConfig:
    out: Path
    trials: tuple[Trial, ...]
    cpus_per_trial: int = 1
    eval: EvalConfig | None = None
    eval_confounders: ConfounderEvalConfig | None = None
    primary: Contrast | None = None

    def folder(self, trial: Trial) -> Path:
        return self.out / trial.name


def _unknown(given: dict, known: set[str], where: str) -> None:
    extra = sorted(set(given) - known)
    if extra:
        raise ConfigError(f"{where}: unknown keys {extra}; known: {', '.join(sorted(known))}")


def _train_config(base: dict, arm: dict, seed: int, cpus: int, where: str) -> TrainConfig:
    known = {f.name for f in fields(TrainConfig)}
    sac_known = {f.name for f in fields(SACConfig)}
    for part, name in ((base, "[base]"), (arm, where)):
        _unknown(part, known, f"{name}")
        _unknown(part.get("sac", {}), sac_known, f"{name}.sac")
    data = TrainConfig().to_json()
    data["rep_mode"] = None  # unless given, derived from the variant, as on the command line
    data["residual_alpha"] = None  # unless given, the residual form's own
    for part in (base, arm):
        data.update({k: v for k, v in part.items() if k != "sac"})
        data["sac"] = {**data["sac"], **part.get("sac", {})}
    data["seed"], data["threads"] = seed, cpus
    try:
        return TrainConfig.from_json(data).validate()
    except (TypeError, ValueError) as exc:
        raise ConfigError(f"{where}: {exc}") from None


def _eval(data: dict | None, cls: type, where: str):
    if data is None:
        return None
    _unknown(data, _EVAL if cls is ConfounderEvalConfig else _EVAL - {"steps"}, where)
    kw = {k: data[k] for k in ("episodes", "seed", "steps") if k in data}
    protocols = tuple(data.get("protocols", ()))
    if cls is ConfounderEvalConfig:
        protocols = tuple(ConfounderProtocol.parse(p) for p in protocols)
    elif not protocols:
        return cls(**kw)
    return cls(protocols=protocols, **kw)


def _protocol_names(data: dict) -> set[str]:
    """Names of the confounder protocols a sweep config evaluates."""
    given = (data.get("eval_confounders") or {}).get("protocols", [])
    return {p.partition("@")[0] for p in given if isinstance(p, str)}


def _primary(data, arms: set[str], protocols: set[str], source: str) -> Contrast | None:
    if data is None:
        return None
    contrast = Contrast.from_json(data, f"{source}: [primary]")
    if contrast.arm not in arms or contrast.baseline not in arms:
        raise ConfigError(f"{source}: [primary] names arms the sweep does not have")
    if contrast.protocol not in protocols:
        raise ConfigError(f"{source}: [primary] protocol {contrast.protocol!r} is not evaluated")
    return contrast


def parse(data: dict, source: str = "sweep config") -> SweepConfig:
    """A :class:`SweepConfig` from the TOML's table (every key checked)."""
    _unknown(data, _TOP, source)
    arms = data.get("arms")
    seeds = data.get("seeds", [0])
    if not isinstance(arms, dict) or not arms:
        raise ConfigError(f"{source}: give at least one [arms.NAME] table")
    if (
        not isinstance(seeds, list)
        or not seeds
        or not all(isinstance(s, int) and s >= 0 for s in seeds)
    ):
        raise ConfigError(f"{source}: seeds must be a list of integers >= 0")
    cpus = data.get("cpus_per_trial", 1)
    if not isinstance(cpus, int) or cpus < 1:
        raise ConfigError(f"{source}: cpus_per_trial must be an integer >= 1")
    bad = [a for a in arms if not _ARM.match(a)]
    if bad:
        raise ConfigError(f"{source}: arm names are letters, digits, _ and . only: {bad}")
    base = data.get("base", {})
    trials = tuple(
        Trial(f"{arm}-s{seed}", arm, seed, _train_config(base, spec, seed, cpus, f"[arms.{arm}]"))
        for arm, spec in arms.items()
        for seed in seeds
    )
    cfg = SweepConfig(
        out=Path(data.get("out", "runs/sweep")),
        trials=trials,
        cpus_per_trial=cpus,
        eval=_eval(data.get("eval"), EvalConfig, "[eval]"),
        eval_confounders=_eval(
            data.get("eval_confounders"), ConfounderEvalConfig, "[eval_confounders]"
        ),
        primary=_primary(data.get("primary"), set(arms), _protocol_names(data), source),
    )
    if cfg.eval is not None:
        replace(cfg.eval, actor="pretrained").validate()  # its protocols and episodes
    if cfg.eval_confounders is not None:
        replace(cfg.eval_confounders, run=cfg.out).validate()
    return cfg


def dumps(data: dict, prefix: str = "") -> str:
    """TOML text of ``data`` (scalars, lists of scalars and nested tables: what a sweep config
    holds), e.g. for a script that writes its grid.

    Example:
        >>> from cftrain.sweeps.config import dumps
        >>> print(dumps({"out": "runs/s", "seeds": [0, 1], "arms": {"none": {"steps": 5}}}))
        out = "runs/s"
        seeds = [0, 1]
        [arms.none]
        steps = 5
    """

    lines = [f"{k} = {json.dumps(v)}" for k, v in data.items() if not isinstance(v, dict)]
    for key, value in data.items():
        if isinstance(value, dict):
            name = f"{prefix}{key}"
            if any(not isinstance(v, dict) for v in value.values()) or not value:
                lines.append(f"[{name}]")
            body = dumps(value, f"{name}.")
            lines += [body] if body else []
    return "\n".join(lines)


def load(path: Path) -> SweepConfig:
    """Read ``path`` (TOML); a missing file, bad TOML or a bad value is one ConfigError."""
    path = Path(path)
    try:
        data = tomllib.loads(path.read_text())
    except OSError as exc:
        raise ConfigError(f"cannot read the sweep config {path}: {exc.strerror}") from None
    except (tomllib.TOMLDecodeError, UnicodeDecodeError) as exc:
        raise ConfigError(f"{path}: not valid TOML ({exc})") from None
    return parse(data, str(path))
