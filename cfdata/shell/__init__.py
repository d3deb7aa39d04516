"""What the three command-line tools share: start-up and the check of what a command needs
(:mod:`~cfdata.shell.app`), one-line errors and exit codes, progress bars
(:mod:`~cfdata.shell.progress`), and commands whose options come from a config dataclass
(:mod:`~cfdata.shell.commands`).

The only cfdata layer besides the tools' own ``cli`` modules that imports typer; it sits just under
the ``cli`` modules and imports :mod:`cfdata.base` only.
"""

from cfdata.base.install import READ, SIMULATE, install_hint
from cfdata.base.version import version
from cfdata.shell.app import fail, guard, needs, require, run_app, version_option
from cfdata.shell.commands import config_command
from cfdata.shell.console import console
from cfdata.shell.progress import Advance, PlainProgress, counter, progress_bar

__all__ = [
    "READ",
    "SIMULATE",
    "Advance",
    "PlainProgress",
    "config_command",
    "console",
    "counter",
    "fail",
    "guard",
    "install_hint",
    "needs",
    "progress_bar",
    "require",
    "run_app",
    "version",
    "version_option",
]
