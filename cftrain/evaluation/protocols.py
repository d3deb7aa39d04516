"""Confounder protocols: what an evaluation shifts (block mass and friction only), as data."""

from __future__ import annotations

import re
from dataclasses import dataclass
from pathlib import Path

from cfdata.base.errors import ConfigError
from cfdata.base.options import option
from cfdata.data.targets import labelled
from cfdata.sim.ranges import ConfounderRange, parse_ranges


@dataclass(frozen=True)
class ConfounderProtocol:
    """Confounders drawn uniformly from ``ranges``; a draw inside all of ``exclude`` (a
    held-out corner) is redrawn."""

    name: str
    ranges: tuple[ConfounderRange, ...]
    exclude: tuple[ConfounderRange, ...] = ()

    def excluded(self, values: dict[str, tuple[float, ...]]) -> bool:
        """Every value of each excluded target inside its range (each block's, stacking2)."""
        return bool(self.exclude) and all(
            r.contains(v[0]) for r in self.exclude for v in labelled(values, r.target)
        )

    @classmethod
    def parse(cls, text: str) -> ConfounderProtocol:
        """``NAME@RANGES`` or ``NAME@RANGES!EXCLUDED``, e.g.
        ``in-range@block_mass=0.015:0.4,floor_friction=0.3:1.2!block_mass=0.3:0.4``."""
        name, at, rest = text.partition("@")
        if not name or not at:
            raise ConfigError(f"cannot read the protocol {text!r}; give NAME@RANGES[!EXCLUDED]")
        if not re.fullmatch(r"[A-Za-z0-9_.-]+", name) or name.startswith("."):
            raise ConfigError(f"protocol name {name!r}: use letters, digits, '-', '_' and '.'")
        ranges, _, exclude = rest.partition("!")
        drawn, excluded = parse_ranges(ranges), parse_ranges(exclude)
        outside = [str(r) for r in excluded if r.target not in {d.target for d in drawn}]
        if outside:
            raise ConfigError(
                f"protocol {name}: an excluded range of no drawn confounder: {outside}"
            )
        return cls(name, drawn, excluded)

    def to_json(self) -> dict:
        return {"ranges": [str(r) for r in self.ranges], "exclude": [str(r) for r in self.exclude]}


@dataclass(frozen=True)
class ConfounderEvalConfig:
    """``cftrain eval-confounders``: a run's checkpoint on confounder protocols."""

    run: Path | None = option(None, "a `cftrain sac` run folder", cli=False)
    checkpoint: int | None = option(None, "checkpoint step (default: the latest)")
    protocols: tuple[ConfounderProtocol, ...] = option(
        (),
        "NAME@RANGES[!EXCLUDED], repeatable, e.g. corner@block_mass=0.3:0.4,floor_friction=1.0:1.2",
        parse=lambda texts: tuple(ConfounderProtocol.parse(t) for t in texts or ()),
        multiple=True,
    )
    episodes: int = option(20, "episodes per protocol (the same seeded episodes for every run)")
    steps: int | None = option(
        None,
        "steps per episode (default: the run's training episode length, so that every input, "
        "the time feature among them, lies in the ranges it trained on)",
    )
    seed: int = option(0, "seed of the episodes")
    out: Path | None = option(None, "output folder (default: RUN/eval/step-N)")
    resume: bool = option(
        False, "continue an interrupted evaluation in the output folder (finished protocols kept)"
    )
    force: bool = option(False, "start over: replace an earlier evaluation in the output folder")

    def validate(self) -> ConfounderEvalConfig:
        if self.run is None or not self.protocols:
            raise ConfigError("give a run folder and at least one --protocols NAME@RANGES")
        if self.episodes < 1 or self.seed < 0:
            raise ConfigError("need --episodes >= 1 and --seed >= 0")
        if self.steps is not None and not 1 <= self.steps <= 834:
            raise ConfigError(f"need 1 <= --steps <= 834, got {self.steps}")
        names = [p.name for p in self.protocols]
        if len(set(names)) != len(names):
            raise ConfigError(f"protocol names repeat: {names}")
        return self
