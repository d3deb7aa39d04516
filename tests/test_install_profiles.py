"""The base install (no extras) reads, validates and exports recordings without the simulator,
torch or SB3, and every command that needs more says which extra to install."""

import subprocess
import sys
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parents[1]
HEAVY = ("torch", "pybullet", "causal_world", "gym", "gymnasium", "stable_baselines3", "rerun")


@pytest.fixture(scope="module")
def base_env(tmp_path_factory) -> Path:
    venv = tmp_path_factory.mktemp("base") / "venv"
    subprocess.run([sys.executable, "-m", "venv", str(venv)], check=True)
    pip = [str(venv / "bin/python"), "-m", "pip", "install", "-q", "--disable-pip-version-check"]
    r = subprocess.run([*pip, str(ROOT)], capture_output=True, text=True, timeout=900)
    assert r.returncode == 0, r.stderr[-2000:]
    return venv / "bin"


@pytest.mark.slow
@pytest.mark.network
def test_the_base_install_reads_validates_and_exports(base_env, cf_file, tmp_path):
    def run(*args):
        return subprocess.run([str(a) for a in args], capture_output=True, text=True, cwd=tmp_path)

    found = run(
        base_env / "python",
        "-c",
        f"import importlib.util as u; print([m for m in {HEAVY!r} if u.find_spec(m)])",
    )
    assert found.stdout.strip() == "[]", found.stdout  # none of them installed
    assert "triplets" in run(base_env / "cfdata", "info", cf_file).stdout
    assert run(base_env / "cfdata", "validate", cf_file).returncode == 0
    r = run(base_env / "cfdata", "export", cf_file, "--out", tmp_path / "e")
    assert r.returncode == 0 and (tmp_path / "e/steps.parquet").is_file(), r.stderr
    proto = (
        "from importlib.resources import files; "
        "print((files('cfdata.format') / 'cfdata.proto').is_file())"
    )
    assert run(base_env / "python", "-c", proto).stdout.strip() == "True"
    path = str(cf_file)
    code = f"import cfdata; print(len(list(cfdata.open_recording({path!r}).triplets())))"
    assert int(run(base_env / "python", "-c", code).stdout) > 0
    generic = (  # a generic MCAP reader with the decoders the base install brings
        "from mcap.reader import make_reader; "
        "from mcap_protobuf.decoder import DecoderFactory as P; "
        "from mcap_ros2.decoder import DecoderFactory as R; import collections; "
        f"f = open({path!r}, 'rb'); n = collections.Counter(); "
        "[n.update([c.topic]) for _, c, m, d in make_reader(f, decoder_factories=[P(), R()])"
        ".iter_decoded_messages()]; print(sorted(n))"
    )
    topics = run(base_env / "python", "-c", generic)
    assert topics.returncode == 0, topics.stderr
    assert "/robot_description" in topics.stdout and "/tf" in topics.stdout
    fit = run(base_env / "cfmodels", "fit", cf_file, "--out", tmp_path / "m")
    assert fit.returncode == 2 and "pip install -e '.[models]'" in fit.stderr
    assert not (tmp_path / "m").exists()
