"""Rerun views of recordings: the TriFinger scene, trails, time series and the blueprint.

``cfdata view`` shows recorded episodes; ``cfmodels viz`` adds a CF model's predictions. Both
write an ``.rrd`` file through the same scene code. rerun-sdk is an optional extra
(``pip install -e '.[viz]'``); :func:`require_rerun` turns its absence into one clear line.
"""

from __future__ import annotations

from cfdata.base.errors import MissingDependencyError
from cfdata.base.install import install_hint

RERUN_VERSION = "0.41"


def require_rerun():
    """Import rerun, or raise a one-line MissingDependencyError saying what to install."""
    try:
        # rerun, pyarrow: imported where used, not at start-up
        import rerun
    except ImportError:
        raise MissingDependencyError(
            f"rerun-sdk {RERUN_VERSION} is not installed; install it with " + install_hint("rerun")
        ) from None
    if not rerun.__version__.startswith(RERUN_VERSION + "."):
        raise MissingDependencyError(
            f"rerun-sdk {rerun.__version__} is installed; these views need {RERUN_VERSION}: "
            + install_hint("rerun")
        )
    return rerun
