"""What the three command-line tools share: start-up, one-line errors and exit codes, progress
bars, and commands whose options come from a config dataclass.

Each tool's ``main`` checks the packages its commands need with ``importlib.util.find_spec``
(nothing is imported), so a missing one gives one line saying what to install, and ``--help``
starts without loading torch or the simulator.
"""

from __future__ import annotations

import contextlib
import dataclasses
import enum
import importlib.util
import inspect
import os
import sys
import time
import types
import typing
from collections.abc import Callable, Iterator
from typing import Annotated, Any

import typer
from rich.console import Console
from rich.markup import escape
from rich.progress import (
    BarColumn,
    MofNCompleteColumn,
    Progress,
    ProgressColumn,
    TextColumn,
    TimeRemainingColumn,
)

from cfdata.errors import CfdataError

console = Console(stderr=True)

#: import name -> what to install. Every package a command of the three tools may need.
PACKAGES = {
    "numpy": "numpy>=2",
    "typer": "typer",
    "rich": "rich",
    "mcap": "mcap",
    "mcap_protobuf": "mcap-protobuf-support",
    "foxglove_schemas_protobuf": "foxglove-schemas-protobuf",
    "google.protobuf": "protobuf",
    "gymnasium": "gymnasium",
    "torch": "torch==2.13.0",
    "pyarrow": "pyarrow",
    "minari": "minari",
    "ray": "ray[default,tune]==2.61.0",
    "matplotlib": "matplotlib",
    "stable_baselines3": "stable-baselines3",
    "pybullet": "pybullet>=3.2.7",
    "gym": "gym==0.26.2",
    "causal_world": "--no-deps causal-world==1.2",
    "rerun": "rerun-sdk==0.41.0",
    "tensorboard": "tensorboard",
    "threadpoolctl": "threadpoolctl",
}
#: import name -> the extra of pyproject.toml that installs it (the base install has the rest).
EXTRAS = {
    "gymnasium": "sim", "pybullet": "sim", "gym": "sim", "causal_world": "sim",
    "threadpoolctl": "sim",
    "torch": "models", "matplotlib": "models", "stable_baselines3": "train", "rerun": "viz",
    "minari": "minari",
    "ray": "ray", "tensorboard": "tensorboard",
}  # fmt: skip
#: What reading a recording needs.
READ = ("numpy", "mcap", "mcap_protobuf", "foxglove_schemas_protobuf", "google.protobuf")
#: What stepping the simulator needs.
SIMULATE = (*READ, "gymnasium", "pybullet", "gym", "causal_world", "threadpoolctl")


def _missing(name: str) -> bool:
    try:
        return importlib.util.find_spec(name) is None
    except (ImportError, ValueError):  # a parent package missing, or a None entry in sys.modules
        return True


def install_hint(*names: str) -> str:
    """``pip install -e '.[extra]'`` (the project's extras) or ``pip install 'a' 'b'`` for
    ``names`` (causal-world on its own line: it needs ``--no-deps``)."""
    specs = [PACKAGES.get(n, n) for n in names]
    plain = [f"'{s}'" for s in specs if not s.startswith("--")]
    commands = [f"pip install {' '.join(plain)}"] if plain else []
    commands += [f"pip install {s}" for s in specs if s.startswith("--")]
    extras = sorted({EXTRAS[n] for n in names if n in EXTRAS})
    if extras:
        via = f"pip install -e '.[{','.join(extras)}]' in the project"
        if "causal_world" in names:
            via += " and pip install --no-deps -r requirements-causal-world.txt"
        return f"{via} (that is: {'; '.join(commands)})"
    return "; ".join(commands)


def require(*names: str) -> None:
    """Exit 2 with one line naming what to install when any of ``names`` is not installed."""
    missing = [n for n in dict.fromkeys(names) if _missing(n)]
    if missing:
        console.print(
            "[red]error:[/red] "
            + escape(
                f"missing dependency {', '.join(missing)}; install it with "
                f"{install_hint(*missing)}, or run `make venv`"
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
    exit 130."""
    try:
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


def _interval() -> float:
    """``$CFDATA_PROGRESS_INTERVAL`` seconds (10 when unset or not a positive number)."""
    try:
        value = float(os.environ.get("CFDATA_PROGRESS_INTERVAL", "10"))
    except ValueError:
        return 10.0
    return value if value >= 0 and value == value else 10.0


class PlainProgress(Progress):
    """Progress for a log, not a terminal (``nohup``, a batch scheduler, a pipe): no bar, but
    one plain line per task on stderr every ``interval`` seconds (``$CFDATA_PROGRESS_INTERVAL``,
    default 10) and a last one when it stops after doing something."""

    def __init__(self, *columns: ProgressColumn, interval: float | None = None) -> None:
        super().__init__(*columns, console=console, disable=True)
        self.interval = interval if interval is not None else _interval()
        self._last = time.monotonic()

    def update(self, task_id: Any, **kwargs: Any) -> None:
        super().update(task_id, **kwargs)
        self._tick()

    def advance(self, task_id: Any, advance: float = 1) -> None:
        super().advance(task_id, advance)
        self._tick()

    def stop(self) -> None:
        super().stop()
        if any(task.completed for task in self.tasks):  # nothing for a refused command
            self.print_lines()

    def _tick(self) -> None:
        if time.monotonic() - self._last >= self.interval:
            self.print_lines()

    def print_lines(self) -> None:
        self._last = time.monotonic()
        for task in self.tasks:
            done = f"{task.completed:g}" + (f"/{task.total:g}" if task.total else "")
            extra = " ".join(str(v) for v in task.fields.values() if str(v).strip())
            line = f"{task.description}: {done}, {task.elapsed or 0.0:.0f} s {extra}".rstrip()
            print(line, file=sys.stderr, flush=True)


def progress_bar(*extra: ProgressColumn) -> Progress:
    """A bar with the task description, count and time left, then ``extra`` columns; when
    stderr is not a terminal, a plain line every 10 s instead (:class:`PlainProgress`)."""
    columns = (
        TextColumn("{task.description}"),
        BarColumn(),
        MofNCompleteColumn(),
        TimeRemainingColumn(),
        *extra,
    )
    if not console.is_terminal:
        return PlainProgress(*columns)
    return Progress(*columns, console=console)


class Advance:
    """``advance(n)`` moves a bar on by n; ``advance.start(total)`` sets a total learned late."""

    def __init__(self, bar: Progress, job: Any) -> None:
        self.bar, self.job = bar, job

    def __call__(self, n: int) -> None:
        self.bar.advance(self.job, n)

    def start(self, total: int) -> None:
        self.bar.update(self.job, total=total)


@contextlib.contextmanager
def counter(description: str, total: int | None) -> Iterator[Advance]:
    """A progress bar over ``total`` items (None: not known yet, see :meth:`Advance.start`)."""
    with progress_bar() as bar:
        yield Advance(bar, bar.add_task(description, total=total))


def version() -> str:
    """The installed version of the toolkit."""
    from importlib.metadata import PackageNotFoundError
    from importlib.metadata import version as installed

    try:
        return installed("causalcf")
    except PackageNotFoundError:
        return "unknown (not installed)"


def version_option(tool: str) -> Any:
    """A ``--version`` option for a tool's root callback: prints ``TOOL VERSION`` and exits."""

    def show(value: bool) -> None:
        if value:
            typer.echo(f"{tool} {version()}")
            raise typer.Exit()

    return typer.Option("--version", callback=show, is_eager=True, help="print the version")


# -- commands from config dataclasses ---------------------------------------------------------
_NONE = type(None)


def _cli_type(tp: Any) -> tuple[Any, Callable[[Any], Any] | None]:
    """The command-line type of a field type, and the conversion back (None: as is)."""
    origin, args = typing.get_origin(tp), typing.get_args(tp)
    if origin in (types.UnionType, typing.Union) and _NONE in args:
        inner = next(a for a in args if a is not _NONE)
        t, conv = _cli_type(inner)
        return t | None, (lambda v: None if v is None else conv(v)) if conv else None
    if origin is tuple:
        item = args[0]
        return str, lambda v: tuple(item(x) for x in str(v).split(",") if x) if v != "" else ()
    return tp, None


def _text(value: Any) -> Any:
    if isinstance(value, tuple):
        return ",".join(str(v.value if isinstance(v, enum.Enum) else v) for v in value)
    return value


@dataclasses.dataclass(frozen=True)
class _Opt:
    name: str  # python parameter name (the field's)
    path: tuple[str, ...]  # nested dataclass fields leading to it
    param: inspect.Parameter
    convert: Callable[[Any], Any] | None


def _options(cls: type, presets: dict[str, Any] | None, path: tuple[str, ...] = ()) -> list[_Opt]:
    hints = typing.get_type_hints(cls)
    out: list[_Opt] = []
    for f in dataclasses.fields(cls):
        if not f.metadata.get("cli", True):
            continue
        tp = hints[f.name]
        if dataclasses.is_dataclass(tp):
            out += _options(tp, presets, (*path, f.name))
            continue
        out.append(_option(f, tp, presets, (*path, f.name)))
    return out


def _default(f: dataclasses.Field) -> Any:
    if f.default is not dataclasses.MISSING:
        return f.default
    return f.default_factory()  # type: ignore[misc]


def _option(f: dataclasses.Field, tp: Any, presets: dict | None, path: tuple[str, ...]) -> _Opt:
    help_text = f.metadata.get("help", "")
    parse = f.metadata.get("parse")
    if f.metadata.get("multiple"):
        cli_tp, convert, default = list[str] | None, parse, None
    elif parse is not None:
        cli_tp, convert = str, parse
        default = f.metadata.get("text")
    else:
        cli_tp, convert = _cli_type(tp)
        default = _text(_default(f))
    if presets:  # every option defaults to the chosen preset's value
        values = {k: _text(_get(p, path)) for k, p in presets.items()}
        shown = ", ".join(f"{k} {v}" for k, v in values.items())
        help_text += (
            f" [default: the preset's, {shown}]" if len(set(map(str, values.values()))) > 1 else ""
        )
        default = None if len(set(map(str, values.values()))) > 1 else default
        cli_tp = cli_tp | None if default is None else cli_tp
    choices = f.metadata.get("choices")
    inner = next((a for a in typing.get_args(tp) if a is not _NONE), tp)
    if choices is None and parse and isinstance(inner, type) and issubclass(inner, enum.Enum):
        text = f.metadata.get("text")  # e.g. "default"
        choices = (*([text] if text else []), *(m.value for m in inner))
    if choices:  # typer shows an Enum's values as the choices and refuses anything else
        cli_tp = enum.StrEnum(f"{f.name}_choices", {c: c for c in choices})  # type: ignore[misc]
        if default is not None and str(default) not in choices:
            default = None
        cli_tp = cli_tp | None if default is None else cli_tp
        convert = (lambda v, p=parse: p(str(v))) if parse else str
    param = inspect.Parameter(
        f.name,
        inspect.Parameter.KEYWORD_ONLY,
        default=default,
        annotation=Annotated[cli_tp, typer.Option(help=help_text)],
    )
    return _Opt(f.name, path, param, convert)


def _converted(o: _Opt, value: Any) -> Any:
    """An option's value as its field wants it; a value that cannot be read is one line."""
    if o.convert is None:
        return value
    try:
        return o.convert(value)
    except (ValueError, TypeError) as exc:
        flag = "--" + o.name.replace("_", "-")
        raise CfdataError(f"{flag}: cannot read {value!r} ({exc})") from None


def _option_with_default(o: _Opt, cls: type) -> _Opt:
    """The preset option itself defaults to the class's preset."""
    default = _get(cls(), o.path)
    tp, info = typing.get_args(o.param.annotation)
    inner = next((a for a in typing.get_args(tp) if a is not _NONE), tp)
    keep = isinstance(inner, type) and issubclass(inner, enum.Enum)  # its choices
    annotation = Annotated[inner if keep else str, info]
    return dataclasses.replace(o, param=o.param.replace(default=default, annotation=annotation))


def _get(obj: Any, path: tuple[str, ...]) -> Any:
    for name in path:
        obj = getattr(obj, name)
    return obj


def _build(base: Any, values: dict[tuple[str, ...], Any]) -> Any:
    """``base`` with the values at the given field paths replaced (nested dataclasses too)."""
    top: dict[str, Any] = {}
    nested: dict[str, dict[tuple[str, ...], Any]] = {}
    for path, v in values.items():
        if len(path) == 1:
            top[path[0]] = v
        else:
            nested.setdefault(path[0], {})[path[1:]] = v
    for name, sub in nested.items():
        top[name] = _build(getattr(base, name), sub)
    return dataclasses.replace(base, **top)


def config_command(
    cls: type,
    *,
    presets: dict[str, Any] | None = None,
    preset_option: str = "preset",
) -> Callable[[Callable], Callable]:
    """Give a command one option per field of the config dataclass ``cls`` (nested dataclasses
    flattened), with the field's default and help; the command receives ``config=cls(...)``.

    With ``presets`` (name -> config), an option the user leaves out keeps the value of the
    preset chosen by ``--<preset_option>``.
    """

    def wrap(fn: Callable) -> Callable:
        sig = inspect.signature(fn)
        hints = typing.get_type_hints(fn, include_extras=True)
        own = [
            p.replace(annotation=hints.get(p.name, p.annotation))
            for p in sig.parameters.values()
            if p.name != "config"
        ]
        opts = [
            _option_with_default(o, cls) if o.path == (preset_option,) else o
            for o in _options(cls, presets)
        ]
        clash = {o.name for o in opts} & {p.name for p in own}
        names = [o.name for o in opts]
        if clash or len(set(names)) != len(names):
            raise TypeError(f"{fn.__name__}: option names collide ({clash or names})")

        def command(**kwargs: Any) -> Any:
            given = {o.path: kwargs.pop(o.name) for o in opts}
            base = cls()
            if presets:
                name = given.pop((preset_option,))
                base = presets.get(name)
                if base is None:
                    raise fail(CfdataError(f"unknown preset {name!r}; known: {', '.join(presets)}"))
                given = {k: v for k, v in given.items() if v is not None}
            with guard():
                values = {o.path: _converted(o, given[o.path]) for o in opts if o.path in given}
                config = _build(base, values)
            return fn(config=config, **kwargs)

        positional = [p for p in own if p.default is inspect.Parameter.empty]
        rest = [p.replace(kind=inspect.Parameter.KEYWORD_ONLY) for p in own if p not in positional]
        command.__signature__ = sig.replace(
            parameters=[*positional, *(o.param for o in opts), *rest], return_annotation=None
        )
        command.__annotations__ = {
            p.name: p.annotation for p in command.__signature__.parameters.values()
        }
        command.__name__, command.__doc__ = fn.__name__, fn.__doc__
        command.__module__, command.__qualname__ = fn.__module__, fn.__qualname__
        command.__cf_needs__ = getattr(fn, "__cf_needs__", ())
        return command

    return wrap


__all__ = [
    "PACKAGES",
    "READ",
    "SIMULATE",
    "config_command",
    "console",
    "counter",
    "fail",
    "guard",
    "needs",
    "progress_bar",
    "require",
    "run_app",
]
