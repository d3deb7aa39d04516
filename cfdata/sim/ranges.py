"""Confounder ranges as data: explicit intervals for block mass and friction, beyond CausalWorld's
spaces A and B when an experiment needs them.

A value outside A and B is accepted only when a range names its target; the ranges are written
into the recording's (or the run's) config, and every latched value is read back from the
simulator (:meth:`cfdata.sim.env.CausalWorldEnv.latch` refuses a value the simulator did not apply).

Example:
    >>> from cfdata.sim.ranges import ConfounderRange
    >>> r = ConfounderRange.parse("block_mass=0.015:0.4")
    >>> r.target.value, r.low, r.high, r.normalise(0.2075)
    ('block_mass', 0.015, 0.4, 0.0)
"""

from __future__ import annotations

import copy
from collections.abc import Iterable
from dataclasses import dataclass
from typing import TYPE_CHECKING

from cfdata.base.errors import ConfigError
from cfdata.base.options import option
from cfdata.data.targets import Target

if TYPE_CHECKING:
    from cfdata.format.header import RecordingHeader

#: What the simulator accepts: a positive mass (0 makes a PyBullet body static), a friction
#: coefficient of 0 or more; the upper limits keep the physics in a regime the robot can move.
LIMITS = {
    Target.BLOCK_MASS: (1e-4, 10.0),
    Target.FLOOR_FRICTION: (0.0, 10.0),
    Target.STAGE_FRICTION: (0.0, 10.0),
}


@dataclass(frozen=True)
class ConfounderRange:
    """``target`` drawn uniformly from ``[low, high]``."""

    target: Target
    low: float
    high: float

    def __post_init__(self) -> None:
        object.__setattr__(self, "target", Target(self.target))
        if self.target not in LIMITS:
            known = ", ".join(t.value for t in LIMITS)
            raise ConfigError(f"no range can be given for {self.target}; ranges take {known}")
        lo, hi = LIMITS[self.target]
        if not self.low < self.high:
            raise ConfigError(f"{self.target} range {self.low}:{self.high} is empty or inverted")
        if self.low < lo or self.high > hi:
            raise ConfigError(
                f"{self.target} range {self.low}:{self.high} is outside what the simulator "
                f"accepts ({lo}:{hi})"
            )

    @classmethod
    def parse(cls, text: str) -> ConfounderRange:
        """``"block_mass=0.015:0.4"``."""
        name, _, interval = text.strip().partition("=")
        low, _, high = interval.partition(":")
        try:
            target = Target(name)
        except ValueError:
            raise ConfigError(f"unknown confounder {name!r} in range {text!r}") from None
        try:
            return cls(target, float(low), float(high))
        except ValueError:
            raise ConfigError(
                f"cannot read the range {text!r}; give e.g. block_mass=0.015:0.4"
            ) from None

    def __str__(self) -> str:
        return f"{self.target.value}={self.low:g}:{self.high:g}"

    def normalise(self, value: float) -> float:
        """``value`` mapped onto [-1, 1] (``low`` -> -1, ``high`` -> 1)."""
        return 2.0 * (float(value) - self.low) / (self.high - self.low) - 1.0

    def contains(self, value: float) -> bool:
        return self.low - 1e-12 <= float(value) <= self.high + 1e-12


def parse_ranges(texts: Iterable[str] | str | None) -> tuple[ConfounderRange, ...]:
    """Ranges from ``--confounder-range`` options (each may hold several, comma-separated); one
    range per target."""
    if texts is None:
        return ()
    items = [texts] if isinstance(texts, str) else list(texts)
    ranges = tuple(ConfounderRange.parse(t) for item in items for t in item.split(",") if t.strip())
    targets = [r.target for r in ranges]
    if len(set(targets)) != len(targets):
        raise ConfigError("one --confounder-range per confounder")
    return ranges


def ranges_option(help: str):
    """A config field of confounder ranges: repeatable on the command line, none by default."""

    return option((), help, parse=parse_ranges, multiple=True)


def range_space(base: dict, ranges: Iterable[ConfounderRange]) -> dict:
    """A CausalWorld-style space dict: ``base`` with the ranged targets' bounds replaced (a
    block mass range for every tool block: stacking2's two)."""
    out = copy.deepcopy(base)
    blocks = [k for k in base if k.startswith("tool_block")] or ["tool_block"]
    for r in ranges:
        if r.target is Target.BLOCK_MASS:
            for name in blocks:
                out.setdefault(name, {})["mass"] = [r.low, r.high]
        else:
            out[r.target.value] = [r.low, r.high]
    return out


def ranges_of(header: RecordingHeader) -> tuple[ConfounderRange, ...]:
    """The confounder ranges a recording's header names (none for older files)."""

    return parse_ranges(list(header.confounder_ranges or ()))
