"""What ``cfdata export`` writes, and where."""

from __future__ import annotations

import re
from dataclasses import dataclass
from enum import StrEnum
from pathlib import Path

from cfdata.base.errors import ConfigError
from cfdata.base.options import option


class ExportFormat(StrEnum):
    PARQUET = "parquet"
    MINARI = "minari"


@dataclass(frozen=True)
class ExportConfig:
    """``cfdata export``: recordings as Parquet tables or a Minari dataset."""

    format: ExportFormat = option(ExportFormat.PARQUET, "parquet or minari")
    out: Path = option(Path("export"), "output folder")
    dataset_id: str = option(
        "", "minari: the dataset id, e.g. causalcf/pushing/cf-v0 (default: from the task and mode)"
    )
    force: bool = option(False, "replace an earlier export")
    allow_incomplete: bool = option(
        False, "export the complete episodes of a recording whose writer did not finish"
    )

    def validate(self) -> ExportConfig:
        if self.dataset_id and not re.fullmatch(r"([\w.-]+/){0,2}[\w.-]+-v\d+", self.dataset_id):
            raise ConfigError(
                f"--dataset-id {self.dataset_id!r}: give (namespace/)(env/)name-vN, e.g. "
                "causalcf/pushing/cf-v0"
            )
        if self.dataset_id and self.format is not ExportFormat.MINARI:
            raise ConfigError("--dataset-id goes with --format minari")
        return self
