"""Errors the toolkit raises on bad input. The CLI turns each into one line and exit code 2."""


class CfdataError(Exception):
    """Base class: a problem with the user's input or files, not a bug."""


class MissingDependencyError(CfdataError):
    """A runtime dependency is missing or broken; the message says what to install."""


class InterventionError(CfdataError):
    """An intervention was refused: unknown target, value outside the space, infeasible state."""


class RecordingError(CfdataError):
    """A recording cannot be read: missing, corrupt, truncated or of an unknown schema version."""


class RecordingNotFoundError(RecordingError):
    pass


class ItemNotFoundError(CfdataError, IndexError):
    """An episode or triplet index a recording or dataset does not hold."""


class CorruptRecordingError(RecordingError):
    pass


class SchemaVersionError(RecordingError):
    pass


class ConfigError(CfdataError):
    """An invalid option or combination of options."""


class OutputError(CfdataError):
    """An output that cannot be written: it exists (without ``--force``), it is another's, its
    folder is not writable or is locked by another writer, or a write failed."""


class ViewerError(CfdataError):
    """The Rerun viewer ``--serve`` runs did not start, or stopped while serving (its last
    message says why)."""


class TargetNotInSpaceError(InterventionError, ConfigError):
    """The task's intervention spaces have no bounds for a target (stacking2's block sizes):
    no draw can succeed, so it is never retried."""
