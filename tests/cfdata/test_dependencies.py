"""A missing dependency gives one line saying what to install, and exit code 2."""

import subprocess
import sys

import pytest

PROGRAM = """
import sys
sys.modules[{module!r}] = None  # makes `import {module}` raise ImportError
sys.argv = ["cfdata", "record", "--count", "1", "--out", {out!r}]
from cfdata.cli import main
main()
"""


@pytest.mark.parametrize(
    "module,hint",
    [("mcap", "pip install 'mcap'"), ("causal_world", "pip install --no-deps causal-world")],
)
def test_missing_dependency_is_one_line(tmp_path, module, hint):
    code = PROGRAM.format(module=module, out=str(tmp_path / "x.mcap"))
    r = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, timeout=120)
    lines = [ln for ln in r.stderr.splitlines() if ln.strip()]
    assert r.returncode == 2, r.stderr
    assert len(lines) == 1 and hint in lines[0], r.stderr
