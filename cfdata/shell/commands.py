"""Commands whose options come from a config dataclass: one option per field (nested
dataclasses flattened), with the field's default, help and choices."""

from __future__ import annotations

import dataclasses
import enum
import inspect
import types
import typing
from collections.abc import Callable
from typing import Annotated, Any

import typer

from cfdata.base.errors import CfdataError
from cfdata.shell.app import fail, guard

_NONE = type(None)


def _cli_type(tp: Any) -> tuple[Any, Callable[[Any], Any] | None]:
    """The command-line type of a field type, and the conversion back (None: as is)."""
    origin = typing.get_origin(tp)
    args = typing.get_args(tp)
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
        cli_tp = list[str] | None
        convert = parse
        default = None
    elif parse is not None:
        cli_tp = str
        convert = parse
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
        own, opts = _parameters(fn, cls, presets, preset_option)

        def command(**kwargs: Any) -> Any:
            given = {o.path: kwargs.pop(o.name) for o in opts}
            config = _config(cls, opts, given, presets, preset_option)
            return fn(config=config, **kwargs)

        return _as_command(command, fn, own, opts)

    return wrap


def _parameters(
    fn: Callable, cls: type, presets: dict | None, preset_option: str
) -> tuple[list[inspect.Parameter], list[_Opt]]:
    """The command's own parameters (all but ``config``) and the options of ``cls``."""
    hints = typing.get_type_hints(fn, include_extras=True)
    own = [
        p.replace(annotation=hints.get(p.name, p.annotation))
        for p in inspect.signature(fn).parameters.values()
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
    return own, opts


def _config(
    cls: type, opts: list[_Opt], given: dict, presets: dict | None, preset_option: str
) -> Any:
    """The config the given option values make (over the chosen preset, if any)."""
    base = cls()
    if presets:
        name = given.pop((preset_option,))
        base = presets.get(name)
        if base is None:
            raise fail(CfdataError(f"unknown preset {name!r}; known: {', '.join(presets)}"))
        given = {k: v for k, v in given.items() if v is not None}
    with guard():
        values = {o.path: _converted(o, given[o.path]) for o in opts if o.path in given}
        return _build(base, values)


def _as_command(
    command: Callable, fn: Callable, own: list[inspect.Parameter], opts: list[_Opt]
) -> Callable:
    """``command`` with the signature typer reads: ``fn``'s positional arguments, one keyword
    per option, then ``fn``'s other keywords; ``fn``'s name, doc and needs."""
    positional = [p for p in own if p.default is inspect.Parameter.empty]
    rest = [p.replace(kind=inspect.Parameter.KEYWORD_ONLY) for p in own if p not in positional]
    command.__signature__ = inspect.signature(fn).replace(
        parameters=[*positional, *(o.param for o in opts), *rest], return_annotation=None
    )
    command.__annotations__ = {
        p.name: p.annotation for p in command.__signature__.parameters.values()
    }
    command.__name__ = fn.__name__
    command.__doc__ = fn.__doc__
    command.__module__ = fn.__module__
    command.__qualname__ = fn.__qualname__
    command.__cf_needs__ = getattr(fn, "__cf_needs__", ())
    return command
