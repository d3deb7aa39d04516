"""Helpers for CLI tests."""


def one_line_error(r) -> str:
    """The single ``error: ...`` line of a failed command (exit 2, no traceback)."""
    assert r.exit_code == 2, r.output
    assert "Traceback" not in r.output
    lines = [line for line in r.output.splitlines() if line.strip()]
    assert len(lines) == 1 and lines[0].startswith("error:"), r.output
    return lines[0]


#: The tools' typer apps, by name.
APPS = {"cfdata": "cfdata.cli", "cfmodels": "cfmodels.cli", "cftrain": "cftrain.cli"}


def invoke(tool, *args):
    """Run a tool (``"cfdata"``, ``"cfmodels"``, ``"cftrain"``, or a typer app) in-process with
    ``args`` (paths and numbers as text): the one in-process runner of the tests."""
    import importlib

    from typer.testing import CliRunner

    app = importlib.import_module(APPS[tool]).app if isinstance(tool, str) else tool
    return CliRunner().invoke(app, [str(a) for a in args])


class Completed:
    """What a command run in a subprocess gave: ``exit_code`` and ``output`` (stdout then
    stderr), like typer's result."""

    def __init__(self, proc) -> None:
        self.exit_code = proc.returncode
        self.output = proc.stdout + proc.stderr


def run_subprocess(tool: str, *args, cwd=None, env=None) -> Completed:
    """The real entry point ``python -m TOOL ARGS`` in a subprocess (paths and numbers as
    text): the one subprocess runner of the tests."""
    import os
    import subprocess
    import sys

    environment = {**os.environ, **(env or {})}
    proc = subprocess.run(
        [sys.executable, "-m", tool, *(str(a) for a in args)],
        capture_output=True,
        text=True,
        cwd=cwd,
        env=environment,
        timeout=600,
    )
    return Completed(proc)


def kill_when(cmd: list, ready, timeout: float = 300, poll: float = 0.01) -> None:
    """Start ``cmd`` and kill it with SIGKILL as soon as ``ready()`` is true (or it ended, or
    ``timeout`` passed): a crash at that moment."""
    import os
    import signal
    import subprocess
    import time

    proc = subprocess.Popen(
        [str(c) for c in cmd], stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL
    )
    deadline = time.monotonic() + timeout
    while not ready() and proc.poll() is None and time.monotonic() < deadline:
        time.sleep(poll)
    os.kill(proc.pid, signal.SIGKILL)
    proc.wait()
