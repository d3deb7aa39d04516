"""The recording modes' registry: a mode is one module, its tests and its row in the docs, and
the CLI offers exactly the modes there are."""

from pathlib import Path

import pytest

from cfdata.base.errors import ConfigError
from cfdata.cli import app
from cfdata.recording import modes
from cfdata.recording.config import NO_INTERVENTION, RecordConfig
from cfdata.recording.modes.base import RecordingMode
from tests import cli
from tests.cli import one_line_error

ROOT = Path(__file__).resolve().parents[4]


def test_the_modes_are_the_modules_of_the_package():
    found = (ROOT / "cfdata/recording/modes").glob("*.py")
    modules = sorted(p.stem for p in found if p.stem not in ("__init__", "base"))
    assert modes.names() == modules and "counterfactual" in modules


@pytest.mark.parametrize("name", modes.names())
def test_every_mode_has_its_class_its_tests_and_its_row(name):
    mode = modes.get(name)
    assert isinstance(mode, RecordingMode) and mode.name == name
    assert type(mode).item is not RecordingMode.item  # it makes items of its own
    assert (ROOT / f"tests/cfdata/recording/modes/test_{name}.py").is_file()
    assert f"| `{name}`" in (ROOT / "docs/recording.md").read_text()


@pytest.mark.parametrize("name", modes.names())
def test_a_config_of_each_mode_keeps_its_rules(name):
    mode = modes.get(name)
    cfg = RecordConfig(mode=name)
    assert cfg.confounders == mode.default_confounders and cfg.recording_mode is mode
    if mode.needs_do_intervention:
        with pytest.raises(ConfigError, match="needs a do-intervention"):
            RecordConfig(mode=name, intervene=NO_INTERVENTION)
    else:
        assert RecordConfig(mode=name, intervene=NO_INTERVENTION).do_target is None


def test_the_cli_offers_every_mode_and_refuses_any_other(tmp_path):
    r = cli.invoke(app, "record", "--help")
    assert all(name in r.output for name in modes.names())
    out = tmp_path / "x.mcap"
    refused = cli.run_subprocess("cfdata", "record", "--mode", "dream", "--out", out)
    error = one_line_error(refused)
    assert "dream" in error and all(name in error for name in modes.names())
    assert not any(tmp_path.iterdir())
