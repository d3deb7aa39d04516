"""The shape of the code: layers that point down, public seams, thin commands, one source of
defaults. These rules are checked here so that they stay true."""

from __future__ import annotations

import ast
import dataclasses
import os
import shutil
import subprocess
import sys
import tomllib
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parents[1]
PACKAGES = ("cfdata", "cfmodels", "cftrain")


def _modules():
    for package in PACKAGES:
        for path in sorted((ROOT / package).rglob("*.py")):
            parts = path.relative_to(ROOT).with_suffix("").parts
            yield ".".join(p for p in parts if p != "__init__"), path


def _imports(tree: ast.AST):
    for node in ast.walk(tree):
        if isinstance(node, ast.Import):
            yield from (a.name for a in node.names)
        elif isinstance(node, ast.ImportFrom) and node.module and node.level == 0:
            yield node.module
            yield from (f"{node.module}.{a.name}" for a in node.names)


def _contracts() -> list[str]:
    config = tomllib.loads((ROOT / "pyproject.toml").read_text())
    return [c["name"] for c in config["tool"]["importlinter"]["contracts"]]


def _lint_imports(root: Path) -> subprocess.CompletedProcess:
    exe = shutil.which("lint-imports", path=str(Path(sys.executable).parent))
    assert exe, "import-linter is a dev dependency: pip install -e '.[dev]'"
    env = {**os.environ, "PYTHONPATH": str(root)}
    return subprocess.run([exe, "--no-cache"], cwd=root, capture_output=True, text=True, env=env)


def test_the_import_contracts_hold():
    """Every import-linter contract of pyproject.toml holds (transitively, lazy imports
    included): the layers of the three packages and of cfdata, what the base install and
    cfmodels may import, and which modules alone may import typer, rerun and Ray."""
    r = _lint_imports(ROOT)
    assert r.returncode == 0, r.stdout + r.stderr
    assert f"{len(_contracts())} kept, 0 broken" in r.stdout


#: contract name -> (module file, an import that breaks that contract alone).
VIOLATIONS = {
    "cftrain -> cfmodels -> cfdata, never upwards": ("cfdata/base/errors.py", "import cftrain"),
    "cfdata's layers point down: cli, shell, recording | export | viz, sim | reports, datasets, "
    "format, data, base": ("cfdata/sim/rollout.py", "import cfdata.recording.items"),
    "cftrain's layers point down: cli, sweeps, analysis, training | evaluation, common": (
        "cftrain/evaluation/protocols.py",
        "import cftrain.training.curve",
    ),
    "no import circle between the modules of any package": (
        "cfdata/datasets/manifest.py",
        "import cfdata.datasets.sources",
    ),
    "the base install (data, format, datasets, reports, Parquet export, shell, base) imports no "
    "simulator": ("cfdata/reports/card.py", "import pybullet"),
    "cfmodels imports no simulator, SB3 or Ray": ("cfmodels/config.py", "import stable_baselines3"),
    "the simulator behind one door: causal_world and pybullet only in cfdata.sim": (
        "cftrain/common/knobs.py",
        "import pybullet",
    ),
    "torch never in cfdata": ("cfdata/recording/items.py", "import torch"),
    "typer only in the command-line modules": ("cfdata/sim/env.py", "import typer"),
    "rerun only in the viz modules": ("cftrain/training/sac.py", "import rerun"),
    "ray only in the Ray modules": ("cftrain/sweeps/sweep.py", "import ray"),
}


def test_breaking_any_contract_fails(tmp_path):
    """Each contract, broken by one added import in a copy of the packages, is reported broken
    (so a contract that could never fail is caught); a new contract needs its violation here."""
    assert set(VIOLATIONS) == set(_contracts())
    for name in (*PACKAGES, "pyproject.toml"):
        copy = shutil.copytree if (ROOT / name).is_dir() else shutil.copy
        copy(ROOT / name, tmp_path / name)
    for path, line in VIOLATIONS.values():
        with open(tmp_path / path, "a") as f:
            f.write(f"\n{line}  # noqa\n")
    r = _lint_imports(tmp_path)
    assert r.returncode != 0
    out = " ".join(r.stdout.split())
    assert f"0 kept, {len(VIOLATIONS)} broken" in out, out
    for name in VIOLATIONS:
        assert f"{name} BROKEN" in out, name


def _simulator_private_names() -> set[str]:
    """Every ``self._name`` the installed causal_world assigns and every ``_method`` it defines:
    its objects' private members."""
    import causal_world

    names = set()
    for path in Path(causal_world.__file__).parent.rglob("*.py"):
        for node in ast.walk(ast.parse(path.read_text())):
            private_def = isinstance(node, ast.FunctionDef) and node.name.startswith("_")
            if private_def and not node.name.startswith("__"):
                names.add(node.name)
            if (
                isinstance(node, ast.Attribute)
                and isinstance(node.ctx, ast.Store)
                and isinstance(node.value, ast.Name)
                and node.value.id == "self"
                and node.attr.startswith("_")
                and not node.attr.startswith("__")
            ):
                names.add(node.attr)
    return names


def test_no_private_member_of_the_simulator_is_used_outside_cfdata_sim():
    """Outside ``cfdata/sim`` (the packages, the benchmarks and the scripts) no attribute of
    another object (not ``self``) is one of the private members CausalWorld's objects keep:
    the rest goes through the adapter's accessors."""
    private = _simulator_private_names()
    assert {"_robot", "_stage", "_task", "_max_motor_torque", "_safety_torque_check"} <= private
    bad = []
    for package in (*PACKAGES, "benchmarks", "scripts"):
        for path in sorted((ROOT / package).rglob("*.py")):
            if path.is_relative_to(ROOT / "cfdata" / "sim"):
                continue
            for node in ast.walk(ast.parse(path.read_text())):
                if (
                    isinstance(node, ast.Attribute)
                    and node.attr in private
                    and not (isinstance(node.value, ast.Name) and node.value.id in ("self", "cls"))
                ):
                    bad.append(f"{path.relative_to(ROOT)}:{node.lineno} .{node.attr}")
    assert not bad, bad


def test_no_private_module_is_imported_from_another_package():
    bad = []
    for name, path in _modules():
        own = name.split(".")[0]
        for imported in _imports(ast.parse(path.read_text())):
            parts = imported.split(".")
            if parts[0] in PACKAGES and parts[0] != own and any(p.startswith("_") for p in parts):
                bad.append(f"{name} imports {imported}")
    assert not bad, bad


def test_reading_a_recording_loads_no_simulator_or_torch(cf_file):
    code = (
        "import sys, cfdata\n"
        f"r = cfdata.open_recording({str(cf_file)!r}); list(r.triplets()); r.summary()\n"
        "heavy = {'pybullet', 'causal_world', 'gym', 'gymnasium', 'torch'} & set(sys.modules)\n"
        "print(sorted(heavy))\n"
    )
    r = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, check=True)
    assert r.stdout.strip() == "[]"


def _cli_functions():
    for package in PACKAGES:
        path = ROOT / package / "cli.py"
        for node in ast.parse(path.read_text()).body:
            if isinstance(node, ast.FunctionDef):
                yield f"{package}.cli.{node.name}", node


@pytest.mark.parametrize("name,node", list(_cli_functions()), ids=lambda v: getattr(v, "name", v))
def test_no_cli_function_is_over_30_lines(name, node):
    lines = node.end_lineno - node.lineno + 1
    assert lines <= 30, f"{name} has {lines} lines"


def _params(app, command):
    import typer.main

    group = typer.main.get_command(app)
    return {p.name: p for p in group.commands[command].params}


@pytest.mark.parametrize(
    "cli,command,config",
    [
        ("cfdata.cli", "record", "cfdata.recording.config:RecordConfig"),
        ("cftrain.cli", "sac", "cftrain.common.config:TrainConfig"),
        ("cftrain.cli", "eval", "cftrain.common.config:EvalConfig"),
        ("cfdata.cli", "view", "cfdata.viz.config:ViewConfig"),
        ("cfmodels.cli", "viz", "cfmodels.viz_config:VizConfig"),
    ],
)
def test_command_defaults_and_help_come_from_the_config(cli, command, config):
    import importlib

    app = importlib.import_module(cli).app
    module, cls = config.split(":")
    cls = getattr(importlib.import_module(module), cls)
    params = _params(app, command)
    checked = 0
    for f in _flat_fields(cls):
        if not f.metadata.get("cli", True):  # set by the command (an argument) or the library
            assert f.name not in params or params[f.name].param_type_name == "argument"
            continue
        p = params[f.name]
        assert p.help.startswith(f.metadata["help"]), f.name
        if f.metadata.get("multiple"):  # a repeatable option: absent means the field's default
            assert p.default is None and p.multiple, f.name
            continue
        default = f.metadata.get("text") or f.default
        if isinstance(default, tuple):
            default = ",".join(str(getattr(v, "value", v)) for v in default)
        assert str(getattr(p.default, "value", p.default)) == str(
            getattr(default, "value", default)
        ), f.name
        checked += 1
    assert checked >= 5


def _flat_fields(cls):
    for f in dataclasses.fields(cls):
        if f.default_factory is not dataclasses.MISSING and dataclasses.is_dataclass(
            f.default_factory
        ):
            yield from _flat_fields(f.default_factory)
        else:
            yield f


def test_fit_options_default_to_the_chosen_preset(fit_file, tmp_path):
    from typer.testing import CliRunner

    from cfmodels.cli import app

    params = _params(app, "fit")
    assert params["preset"].default == "default"
    assert params["hidden"].default is None and "paper 32, default 64" in params["hidden"].help
    r = CliRunner().invoke(
        app,
        ["fit", str(fit_file), "--preset", "paper", "--epochs", "1", "--out", str(tmp_path / "m")],
    )
    assert r.exit_code == 0, r.output
    import json

    saved = json.loads((tmp_path / "m/config.json").read_text())
    assert saved["model"]["hidden"] == 32 and saved["epochs"] == 1 and saved["preset"] == "paper"


def test_no_public_name_of_cfdata_is_shadowed_by_one_of_its_sub_packages():
    """``cfdata.record`` is the recording function: a sub-package of that name would replace it
    as soon as anything imported the sub-package."""
    import cfdata

    layers = {p.name for p in (ROOT / "cfdata").iterdir() if (p / "__init__.py").is_file()}
    layers |= {p.stem for p in (ROOT / "cfdata").glob("*.py")}
    assert not layers & set(cfdata.__all__), layers & set(cfdata.__all__)


def test_no_test_module_imports_another():
    """Shared test helpers live in a helper module (tests/helpers.py, cli.py, rrd.py), never in
    a test module or a conftest.py another module imports (pytest loads those itself)."""
    bad = []
    for path in sorted((ROOT / "tests").rglob("*.py")):
        for imported in _imports(ast.parse(path.read_text())):
            if imported.startswith("tests.") and any(
                part.startswith("test_") or part == "conftest" for part in imported.split(".")
            ):
                bad.append(f"{path.relative_to(ROOT)} imports {imported}")
    assert not bad, bad


#: Functions that are data templates (a card's Markdown, a Rerun blueprint's layout): long
#: because what they lay out is long, not because they do many things.
DATA_TEMPLATES = {"cfdata/reports/card.py:card", "cfdata/viz/blueprint.py:blueprint"}


def test_no_function_is_over_55_lines_outside_data_templates():
    long = []
    for folder in (*PACKAGES, "benchmarks", "scripts"):
        for path in sorted((ROOT / folder).rglob("*.py")):
            for node in ast.walk(ast.parse(path.read_text())):
                if isinstance(node, ast.FunctionDef | ast.AsyncFunctionDef):
                    lines = node.end_lineno - node.lineno + 1
                    name = f"{path.relative_to(ROOT)}:{node.name}"
                    if lines > 55 and name not in DATA_TEMPLATES:
                        long.append(f"{name} has {lines} lines")
    assert not long, long


def test_every_example_in_a_docstring_is_a_doctest():
    """An ``Example:`` block shows ``>>>`` lines, so that ``--doctest-modules`` runs it."""
    plain = []
    for name, path in _modules():
        tree = ast.parse(path.read_text())
        for node in ast.walk(tree):
            if isinstance(node, ast.Module | ast.ClassDef | ast.FunctionDef):
                doc = ast.get_docstring(node) or ""
                if "Example:" in doc and ">>>" not in doc.split("Example:", 1)[1]:
                    plain.append(f"{name}.{getattr(node, 'name', '')}")
    assert not plain, plain


def _undefined(source: str) -> set[str]:
    """The names a piece of code reads that it neither assigns nor imports (builtins aside)."""
    import builtins

    defined, used = set(dir(builtins)), set()
    for n in ast.walk(ast.parse(source)):
        if isinstance(n, ast.Name):
            (defined if isinstance(n.ctx, ast.Store | ast.Del) else used).add(n.id)
        elif isinstance(n, ast.Import | ast.ImportFrom):
            defined |= {(a.asname or a.name).split(".")[0] for a in n.names}
        elif isinstance(n, ast.FunctionDef | ast.ClassDef):
            defined.add(n.name)
        elif isinstance(n, ast.arg):
            defined.add(n.arg)
        elif isinstance(n, ast.ExceptHandler) and n.name:
            defined.add(n.name)
    return used - defined


def test_every_doctest_makes_what_it_uses():
    """A reader can paste an example as it is: it imports or makes every name it reads (the
    module's own names too), with no fixture from a conftest."""
    import doctest

    parser = doctest.DocTestParser()
    short = []
    for name, path in _modules():
        for node in ast.walk(ast.parse(path.read_text())):
            if isinstance(node, ast.Module | ast.ClassDef | ast.FunctionDef):
                doc = ast.get_docstring(node) or ""
                source = "\n".join(e.source for e in parser.get_examples(doc))
                if missing := _undefined(source):
                    short.append(f"{name}.{getattr(node, 'name', '')}: {sorted(missing)}")
    assert not short, short
