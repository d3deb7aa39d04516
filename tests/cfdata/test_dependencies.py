"""A missing dependency gives one line saying what to install, and exit code 2; nothing is
imported to find out, so ``--help`` starts without torch or the simulator."""

import subprocess
import sys

import pytest

PROGRAM = """
import sys
sys.modules[{module!r}] = None  # makes `import {module}` raise ImportError
sys.argv = [{tool!r}, *{args!r}]
from {tool}.cli import main
main()
"""


def _run(
    tool: str, args: list[str], module: str = "nothing-missing"
) -> subprocess.CompletedProcess:
    code = PROGRAM.format(module=module, tool=tool, args=args)
    return subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, timeout=120)


@pytest.mark.parametrize(
    "tool,args,module,hint",
    [
        ("cfdata", ["record", "--count", "1"], "mcap", "pip install 'mcap'"),
        (
            "cfdata",
            ["record", "--count", "1"],
            "causal_world",
            "pip install --no-deps causal-world",
        ),
        ("cfdata", ["info", "x.mcap"], "google.protobuf", "pip install 'protobuf'"),
        ("cfdata", ["view", "x.mcap"], "rerun", "pip install 'rerun-sdk==0.41.0'"),
        ("cfmodels", ["fit", "x.mcap"], "pyarrow", "pip install 'pyarrow'"),
        ("cfmodels", ["eval", "x.mcap", "--model", "m"], "torch", "pip install 'torch==2.13.0'"),
        ("cftrain", ["sac"], "stable_baselines3", "pip install 'stable-baselines3'"),
        ("cftrain", ["report", "r"], "matplotlib", "pip install 'matplotlib'"),
        ("cfmodels", ["fit", "x.mcap"], "torch", "pip install -e '.[models]'"),
        ("cftrain", ["sac"], "stable_baselines3", "pip install -e '.[train]'"),
        ("cfdata", ["record"], "causal_world", "-r requirements-causal-world.txt"),
        ("cfdata", ["export", "x.mcap", "--format", "minari"], "minari", ".[minari]"),
    ],
)
def test_missing_dependency_is_one_line(tmp_path, tool, args, module, hint):
    r = _run(tool, [a if a != "x.mcap" else str(tmp_path / a) for a in args], module)
    lines = [ln for ln in r.stderr.splitlines() if ln.strip()]
    assert r.returncode == 2, r.stderr
    assert len(lines) == 1 and hint in lines[0] and module in lines[0], r.stderr
    assert not list(tmp_path.iterdir())


@pytest.mark.parametrize("tool", ["cfdata", "cfmodels", "cftrain"])
def test_help_imports_neither_torch_nor_the_simulator(tool):
    code = PROGRAM.format(module="nothing-missing", tool=tool, args=["--help"]).replace(
        "main()",
        "try:\n    main()\nexcept SystemExit:\n    pass\n"
        "heavy = {'torch', 'pybullet', 'causal_world', 'gym', 'gymnasium', 'numpy'}\n"
        "print(sorted(heavy & set(sys.modules)))",
    )
    r = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, timeout=120)
    assert r.stdout.strip().endswith("[]"), r.stdout[-300:]


def test_messages_are_printed_as_written_brackets_included(capsys):
    from cfdata import shell
    from cfdata.base.errors import ConfigError

    shell.fail(ConfigError("install [models] or pass --net-arch [256, 256]"))
    assert "install [models] or pass --net-arch [256, 256]" in capsys.readouterr().err


NO_TORCH = """
import sys
class NoTorch:  # as if torch were not installed (nothing in sys.modules, unlike PROGRAM)
    def find_spec(self, name, path=None, target=None):
        if name.split(".")[0] == "torch":
            raise ModuleNotFoundError(f"No module named {{name!r}}", name=name)
sys.meta_path.insert(0, NoTorch())
sys.argv = ["cfdata", *{args!r}]
from cfdata.cli import main
main()
"""


def _without_torch(args: list[str]) -> subprocess.CompletedProcess:
    code = NO_TORCH.format(args=args)
    return subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, timeout=120)


def test_recording_with_the_pretrained_actor_needs_no_torch(tmp_path):
    """The `sim` extra has no torch: recording and re-simulating run without it (in this
    process: one worker)."""
    out = tmp_path / "r.mcap"
    r = _without_torch(["record", "--count", "2", "--horizon", "4", "--out", str(out)])
    assert r.returncode == 0, r.stderr
    r = _without_torch(["validate", str(out), "--resimulate", "2"])
    assert r.returncode == 0, r.stderr


def test_an_sb3_actor_without_torch_is_one_line(tmp_path):
    (tmp_path / "agent.zip").write_bytes(b"")
    args = ["record", "--count", "1", "--actor", str(tmp_path / "agent.zip")]
    r = _without_torch([*args, "--out", str(tmp_path / "r.mcap")])
    lines = [ln for ln in r.stderr.splitlines() if ln.strip()]
    assert r.returncode == 2 and len(lines) == 1 and "torch" in lines[0], r.stderr
