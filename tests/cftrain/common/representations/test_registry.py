"""The representation arms' registry: an arm is one module, its tests and its page, and the CLI
offers exactly the arms there are."""

from pathlib import Path

import pytest

from cftrain.cli import app
from cftrain.common import representations
from cftrain.common.config import TrainConfig
from cftrain.common.representations.base import Representation
from tests import cli
from tests.cli import one_line_error

ROOT = Path(__file__).resolve().parents[4]
PACKAGE = ROOT / "cftrain/common/representations"


def test_the_arms_are_the_modules_of_the_package():
    modules = sorted(
        p.stem.replace("_", "-") for p in PACKAGE.glob("*.py") if p.stem not in ("__init__", "base")
    )
    assert representations.names() == modules and {"none", "constant"} <= set(modules)


@pytest.mark.parametrize("name", representations.names())
def test_every_arm_has_its_class_its_tests_and_its_page(name):
    arm = representations.get(name)
    assert isinstance(arm, Representation) and arm.name == name
    stem = name.replace("-", "_")
    assert (ROOT / f"tests/cftrain/common/representations/test_{stem}.py").is_file()
    page = ROOT / f"docs/representations/{name}.md"
    assert page.is_file(), f"docs/representations/{name}.md: every arm has its page"
    assert f"representations/{name}.md" in (ROOT / "docs/training.md").read_text()
    assert ("PRIVILEGED" in page.read_text()) == arm.privileged


@pytest.mark.parametrize("name", representations.names())
def test_a_run_config_keeps_its_arm_by_name(name):
    cfg = TrainConfig(rep_mode=name)
    assert TrainConfig.from_json(cfg.to_json()).arm is representations.get(name)


def test_the_cli_offers_every_arm_and_refuses_any_other(tmp_path):
    r = cli.invoke(app, "sac", "--help")
    assert all(name in r.output for name in representations.names())
    refused = cli.run_subprocess("cftrain", "sac", "--rep-mode", "psychic", "--out", tmp_path / "r")
    error = one_line_error(refused)
    assert "psychic" in error and all(name in error for name in representations.names())
    assert not (tmp_path / "r").exists()
