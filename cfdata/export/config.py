"""What ``cfdata export`` writes, and where."""

from __future__ import annotations

import re
from dataclasses import dataclass
from pathlib import Path

from cfdata.base.errors import ConfigError
from cfdata.base.options import option
from cfdata.export import formats


@dataclass(frozen=True)
class ExportConfig:
    """``cfdata export``: recordings in one of the formats of :mod:`cfdata.export.formats`."""

    format: str = option("parquet", "the format", choices=tuple(formats.names()))
    out: Path = option(Path("export"), "output folder")
    dataset_id: str = option(
        "", "minari: the dataset id, e.g. causalcf/pushing/cf-v0 (default: from the task and mode)"
    )
    force: bool = option(False, "replace an earlier export")
    allow_incomplete: bool = option(
        False, "export the complete episodes of a recording whose writer did not finish"
    )

    def validate(self) -> ExportConfig:
        formats.load(self.format)  # one line naming the formats if it is none of them
        if self.dataset_id and not re.fullmatch(r"([\w.-]+/){0,2}[\w.-]+-v\d+", self.dataset_id):
            raise ConfigError(
                f"--dataset-id {self.dataset_id!r}: give (namespace/)(env/)name-vN, e.g. "
                "causalcf/pushing/cf-v0"
            )
        own = {f: formats.load(f).OPTIONS for f in formats.names()}
        for name in sorted(set().union(*own.values()) - set(own[self.format])):
            if getattr(self, name) != getattr(ExportConfig, name):
                owners = [f for f, options in own.items() if name in options]
                option = "--" + name.replace("_", "-")
                raise ConfigError(f"{option} goes with --format {' or '.join(owners)}")
        return self
