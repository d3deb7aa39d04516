"""Errors of the CF-model commands; like every :class:`~cfdata.base.errors.CfdataError` the CLI
turns them into one line and exit code 2."""

from cfdata.base.errors import CfdataError


class DatasetError(CfdataError):
    """Recordings that cannot be fitted on: no triplets, mixed tasks, layouts or horizons."""


class CheckpointError(CfdataError):
    """A model folder or checkpoint that is missing, corrupt or made for other data."""


class FitError(CfdataError):
    """A fit that cannot go on: its loss is no longer a finite number."""
