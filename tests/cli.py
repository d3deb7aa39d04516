"""Helpers for CLI tests."""


def one_line_error(r) -> str:
    """The single ``error: ...`` line of a failed command (exit 2, no traceback)."""
    assert r.exit_code == 2, r.output
    assert "Traceback" not in r.output
    lines = [line for line in r.output.splitlines() if line.strip()]
    assert len(lines) == 1 and lines[0].startswith("error:"), r.output
    return lines[0]


def invoke(app, *args):
    """Run a typer ``app`` in-process with ``args`` (paths and numbers as text)."""
    from typer.testing import CliRunner

    return CliRunner().invoke(app, [str(a) for a in args])
