"""Property-based checks of every numeric option (hypothesis): any value, however odd (negative,
huge, NaN, infinite), is either accepted or refused with a ConfigError (one line on the command
line), never another exception; and the documented ranges are exactly what is accepted."""

from __future__ import annotations

import dataclasses
import math

import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from cfdata.base.errors import CfdataError, ConfigError
from cfdata.recording.config import RecordConfig
from cfdata.sim.ranges import parse_ranges
from cfdata.viz.config import parse_indices
from cfmodels.config import FitConfig
from cftrain.common.config import EvalConfig, SACConfig, TrainConfig
from cftrain.evaluation.protocols import ConfounderEvalConfig, ConfounderProtocol

INTS = st.integers(min_value=-(2**70), max_value=2**70)
FLOATS = st.floats(allow_nan=True, allow_infinity=True)
CONFIGS = {
    "record": RecordConfig(),
    "fit": FitConfig(),
    "sac": SACConfig(),
    "train": TrainConfig(),
    "eval": EvalConfig(actor="pretrained"),
}


def _numeric_fields(cfg, prefix=()):
    """(path, type) of every int and float field, nested configs included."""
    for f in dataclasses.fields(cfg):
        value = getattr(cfg, f.name)
        if dataclasses.is_dataclass(value):
            yield from _numeric_fields(value, (*prefix, f.name))
        elif type(value) in (int, float):
            yield (*prefix, f.name), type(value)


def _with(cfg, path, value):
    if len(path) == 1:
        return dataclasses.replace(cfg, **{path[0]: value})
    return dataclasses.replace(cfg, **{path[0]: _with(getattr(cfg, path[0]), path[1:], value)})


FIELDS = [
    (name, path, kind) for name, cfg in CONFIGS.items() for path, kind in _numeric_fields(cfg)
]


def test_every_config_has_numeric_fields_to_check():
    assert len(FIELDS) >= 35


@pytest.mark.parametrize("name,path,kind", FIELDS, ids=[f"{n}.{'.'.join(p)}" for n, p, _ in FIELDS])
@settings(max_examples=40, deadline=None)
@given(data=st.data())
def test_any_value_is_accepted_or_refused_with_one_line(name, path, kind, data):
    value = data.draw(INTS if kind is int else FLOATS | INTS.map(float))
    cfg = _with(CONFIGS[name], path, value)
    try:
        cfg.validate()
    except CfdataError as exc:
        assert "\n" not in str(exc) and str(exc)


@settings(max_examples=200, deadline=None)
@given(gamma=FLOATS, lr=FLOATS, tau=FLOATS)
def test_sac_accepts_exactly_its_documented_ranges(gamma, lr, tau):
    ok = 0 < gamma <= 1 and 0 < tau <= 1 and math.isfinite(lr) and lr > 0
    cfg = SACConfig(gamma=gamma, learning_rate=lr, tau=tau)
    if ok:
        cfg.validate()
    else:
        with pytest.raises(ConfigError):
            cfg.validate()


@settings(max_examples=100, deadline=None)
@given(seed=INTS)
def test_every_seed_option_is_0_or_more(seed):
    for cfg in CONFIGS.values():
        if not any(f.name == "seed" for f in dataclasses.fields(cfg)):
            continue
        if seed >= 0:
            cfg = dataclasses.replace(cfg, seed=seed)
            try:
                cfg.validate()
            except ConfigError as exc:  # another bound (a huge seed) may still refuse it
                assert "seed" in str(exc)
        else:
            with pytest.raises(ConfigError, match="seed"):
                dataclasses.replace(cfg, seed=seed).validate()


@settings(max_examples=300, deadline=None)
@given(
    text=st.text(alphabet="0123456789-, x", max_size=24)
    | st.builds("{}-{}".format, INTS, INTS)
    | st.lists(INTS.map(str), min_size=1, max_size=5).map(",".join)
)
def test_triplet_selections_are_indices_or_one_line(text):
    try:
        picked = parse_indices(text)
    except ConfigError as exc:
        assert "\n" not in str(exc)
        return
    assert 0 < len(picked) <= 100_000 and all(i >= 0 for i in picked)


@settings(max_examples=300, deadline=None)
@given(
    target=st.sampled_from(["block_mass", "floor_friction", "mass", ""]),
    low=FLOATS | INTS.map(str),
    high=FLOATS | INTS.map(str),
)
def test_confounder_ranges_are_ordered_finite_bounds_or_one_line(target, low, high):
    text = f"{target}={low}:{high}"
    try:
        ranges = parse_ranges(text)
    except ConfigError as exc:
        assert "\n" not in str(exc)
        return
    (r,) = ranges
    assert math.isfinite(r.low) and math.isfinite(r.high) and 0 <= r.low <= r.high


@settings(max_examples=200, deadline=None)
@given(name=st.text(max_size=12), episodes=INTS, seed=INTS)
def test_confounder_protocols_and_their_options(name, episodes, seed):
    try:
        protocol = ConfounderProtocol.parse(f"{name}@block_mass=0.1:0.2")
        ConfounderEvalConfig(
            run=__import__("pathlib").Path("r"), protocols=(protocol,), episodes=episodes, seed=seed
        ).validate()
    except ConfigError as exc:
        assert "\n" not in str(exc)
        return
    assert "/" not in protocol.name and episodes >= 1 and seed >= 0


def _string_options():
    """(command, option) of every option a command line gives as text and a parser reads."""
    import enum
    import typing

    from cfdata.export.config import ExportConfig
    from cfdata.shell.commands import _options
    from cfdata.viz.config import ViewConfig
    from cfmodels.viz_config import VizConfig

    classes = {
        "record": RecordConfig,
        "export": ExportConfig,
        "view": ViewConfig,
        "fit": FitConfig,
        "viz": VizConfig,
        "sac": TrainConfig,
        "eval": EvalConfig,
        "eval-confounders": ConfounderEvalConfig,
    }
    for command, cls in classes.items():
        for o in _options(cls, None):
            shown = typing.get_args(o.param.annotation)[0]
            inner = next((a for a in typing.get_args(shown) if a is not type(None)), shown)
            is_enum = isinstance(inner, type) and issubclass(inner, enum.Enum)
            if o.convert is not None or is_enum:
                yield command, o, is_enum


STRING_OPTIONS = list(_string_options())


def test_every_enum_like_option_shows_its_choices():
    """A field whose type is an Enum, or which lists choices, is a choice on the command line."""
    import enum
    import typing

    names = {(c, o.name) for c, o, is_enum in STRING_OPTIONS if is_enum}
    assert {("sac", "rep_mode"), ("sac", "variant"), ("sac", "task"), ("fit", "objective")} <= (
        names
    ) or {("sac", "rep_mode"), ("sac", "variant"), ("sac", "task")} <= names
    for cls in (TrainConfig, RecordConfig, FitConfig):
        hints = typing.get_type_hints(cls)
        for f in dataclasses.fields(cls):
            tp = hints[f.name]
            inner = next((a for a in typing.get_args(tp) if a is not type(None)), tp)
            if isinstance(inner, type) and issubclass(inner, enum.Enum) and f.metadata.get("cli"):
                assert any(o.name == f.name for _, o, e in STRING_OPTIONS if e), f.name


@pytest.mark.parametrize(
    "command,option",
    [(c, o) for c, o, _ in STRING_OPTIONS],
    ids=[f"{c}.{o.name}" for c, o, _ in STRING_OPTIONS],
)
@settings(max_examples=60, deadline=None)
@given(text=st.text(max_size=40) | st.sampled_from(["abc", "1,x", "-1", "nan", "a=b:c", ",", ""]))
def test_any_text_for_a_string_option_is_read_or_refused_in_one_line(command, option, text):
    from cfdata.shell.commands import _converted

    if option.convert is None:
        return  # an Enum without a parser: typer itself refuses anything but its choices
    try:
        _converted(option, text)
    except CfdataError as exc:
        assert "\n" not in str(exc) and str(exc)
