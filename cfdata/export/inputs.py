"""What every export format reads first: the recordings it is given (an unfinished one refused
unless asked for), and the wording every format uses for privileged columns and the
normalisation."""

from __future__ import annotations

from pathlib import Path

from cfdata.base.errors import ConfigError
from cfdata.datasets.sources import expand
from cfdata.format.reader import Recording, open_recording

#: The prefix of a column that holds a true confounder: for evaluation only.
PRIVILEGED = "privileged."
#: How an observation relates to its physical value.
NORMALISATION = (
    "observation = 2 * (raw - low) / (high - low) - 1 for the values marked normalised, with "
    "low and high from observation_low / observation_high; raw = (observation + 1) / 2 * "
    "(high - low) + low"
)


def open_all(files: list[Path], allow_incomplete: bool) -> tuple[list[Recording], list[str]]:
    """The recordings of ``files`` and the names of those whose writer did not finish (refused
    unless ``allow_incomplete``); recordings of different observation layouts (tasks) are
    refused."""

    recordings = [open_recording(f) for f in expand(files)]
    missing = [r.path.name for r in recordings if not r.complete]
    if missing and not allow_incomplete:
        raise ConfigError(
            f"{missing[0]} is incomplete (its writer did not finish): recover it with "
            "`cfdata recover`, or pass --allow-incomplete to export its complete episodes"
        )
    if len({r.layout for r in recordings}) > 1:
        tasks = sorted({r.task for r in recordings})
        raise ConfigError(
            f"the recordings have different observation layouts ({', '.join(tasks)}): "
            "export each task apart"
        )
    return recordings, missing


def torn_note(missing: list[str]) -> str:
    """What a format's summary line adds when recordings were incomplete ("" when none)."""
    return f" ({', '.join(missing)} incomplete: complete episodes only)" if missing else ""
