"""Start-up, one-line errors and exit codes: each tool's ``main`` checks the packages its
commands need with ``importlib.util.find_spec`` (nothing is imported), so a missing one gives one
line saying what to install, and ``--help`` starts without loading torch or the simulator."""

from __future__ import annotations

import contextlib
import sys
from collections.abc import Callable, Iterator
from typing import Any

import typer
from rich.markup import escape

from cfdata.base.errors import CfdataError
from cfdata.base.install import install_hint, missing
from cfdata.base.outputs import tidy_on_refusal
from cfdata.base.version import version
from cfdata.shell.console import console


def require(*names: str) -> None:
    """Exit 2 with one line naming what to install when any of ``names`` is not installed."""
    absent = [n for n in dict.fromkeys(names) if missing(n)]
    if absent:
        console.print(
            "[red]error:[/red] "
            + escape(
                f"missing dependency {', '.join(absent)}; install it with "
                f"{install_hint(*absent)}, or run `make venv`"
            ),
            highlight=False,
            soft_wrap=True,
        )
        raise typer.Exit(code=2)


def needs(*names: str) -> Callable[[Callable], Callable]:
    """Mark a command as needing ``names`` (checked before it runs, see :func:`run_app`)."""

    def mark(fn: Callable) -> Callable:
        fn.__cf_needs__ = (*getattr(fn, "__cf_needs__", ()), *names)
        return fn

    return mark


def run_app(app: typer.Typer, base: tuple[str, ...] = ("typer", "rich")) -> None:
    """Run ``app`` after checking ``base`` and the needs of the chosen command."""
    try:
        require(*base)
        command = _chosen(app, sys.argv[1:])
        if command is not None and "--help" not in sys.argv:
            require(*getattr(command, "__cf_needs__", ()))
        if len(sys.argv) <= 1:
            app()  # no arguments: the help
        code = app(standalone_mode=False)
    except typer.Exit as exc:
        sys.exit(exc.exit_code)
    except typer.TyperException as exc:  # a usage error: one line, like every other error
        message = exc.format_message() if hasattr(exc, "format_message") else str(exc)
        first = message.strip().splitlines()[0] if message.strip() else type(exc).__name__
        console.print(
            f"[red]error:[/red] {escape(first)} (see --help)", highlight=False, soft_wrap=True
        )
        sys.exit(getattr(exc, "exit_code", 2))
    except BrokenPipeError:
        sys.exit(0)
    sys.exit(code if isinstance(code, int) else 0)


def _chosen(app: typer.Typer, argv: list[str]) -> Callable | None:
    names = {
        c.name or c.callback.__name__.replace("_", "-"): c.callback for c in app.registered_commands
    }
    return next((names[a] for a in argv if a in names), None)


def fail(exc: CfdataError) -> typer.Exit:
    """Print ``error: <message>`` on one line; the caller raises the returned exit (code 2)."""
    console.print(f"[red]error:[/red] {escape(str(exc))}", highlight=False, soft_wrap=True)
    return typer.Exit(code=2)


@contextlib.contextmanager
def guard(interrupted: str | None = None) -> Iterator[None]:
    """Turn a :class:`CfdataError` into one line and exit 2, Ctrl-C into ``interrupted`` and
    exit 130. The folders its checks and locks made are removed again if a refusal leaves them
    empty (:func:`cfdata.base.outputs.tidy_on_refusal`)."""
    try:
        with tidy_on_refusal():
            yield
    except CfdataError as exc:
        raise fail(exc) from None
    except ImportError as exc:  # a package this command needs only on some paths
        name = (exc.name or "?").split(".")[0]
        raise fail(
            CfdataError(
                f"missing dependency {name}; install it with {install_hint(name)}, or run "
                "`make venv`"
            )
        ) from None
    except KeyboardInterrupt:
        console.print(f"interrupted: {escape(interrupted or 'stopped')}", highlight=False)
        raise typer.Exit(code=130) from None


def version_option(tool: str) -> Any:
    """A ``--version`` option for a tool's root callback: prints ``TOOL VERSION`` and exits."""

    def show(value: bool) -> None:
        if value:
            typer.echo(f"{tool} {version()}")
            raise typer.Exit()

    return typer.Option("--version", callback=show, is_eager=True, help="print the version")
