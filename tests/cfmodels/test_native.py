"""The C++ loops (cfmodels.native): the encoder's GRU against nn.GRU, the build's fallback, its
record of a failed build and its lock."""

from __future__ import annotations

import os
import subprocess
import sys
import time
import warnings
from pathlib import Path

import numpy as np
import pytest
import torch
from torch.utils.file_baton import FileBaton

from cfdata.base import jsonfile
from cfdata.data.layout import LAYOUT
from cfmodels import fused_gru, native
from cfmodels.config import DEFAULT
from cfmodels.model import CFModel
from cfmodels.normaliser import Normaliser

#: A process asking for the C++ loops of the source named by its argument.
KERNELS = (
    "import sys; from pathlib import Path; from cfmodels import native; "
    "native.SOURCE = Path(sys.argv[1]); print(native.kernels() is not None)"
)


@pytest.fixture
def built(monkeypatch) -> bool:
    """Whether the C++ loops are built here: where a C++ compiler is found they must be; where
    none is, the Python loops must be the ones used, and a warning says these tests check them."""
    monkeypatch.setenv(native.ENV, "1")
    if native.compiler() is None:
        assert native.kernels() is None
        warnings.warn(
            "no C++ compiler: the native tests check the Python loops", RuntimeWarning, stacklevel=1
        )
        return False
    assert native.kernels() is not None  # a compiler and ninja are on this machine
    return True


@pytest.fixture
def broken(tmp_path, monkeypatch) -> Path:
    """A source that does not build, asked for with a cache folder of the test's own."""
    source = tmp_path / "fused.cpp"
    source.write_text("#error this source does not build\n")
    monkeypatch.setattr(native, "SOURCE", source)
    monkeypatch.setenv("XDG_CACHE_HOME", str(tmp_path / "cache"))
    monkeypatch.setenv(native.ENV, "1")
    monkeypatch.delenv(native.RETRY_ENV, raising=False)
    return source


def _kernels_elsewhere(source: Path, **env: str) -> subprocess.CompletedProcess:
    """Another process asking for the C++ loops of ``source`` (with ``env`` added)."""
    return subprocess.run(
        [sys.executable, "-c", KERNELS, str(source)],
        capture_output=True,
        text=True,
        env={**os.environ, **env},
        timeout=120,
    )


def _lines(text: str) -> list[str]:
    return [line for line in text.splitlines() if line.strip()]


def _gru(dtype) -> torch.nn.GRU:
    torch.manual_seed(0)
    return torch.nn.GRU(5, 4, batch_first=True).to(dtype)


@pytest.mark.parametrize(("rows", "steps"), [(1, 1), (3, 1), (1, 7), (6, 9)])
def test_the_grus_last_state_and_gradients_are_nn_grus(built, rows, steps):
    gru = _gru(torch.float64)
    e = torch.randn(rows, steps, 5, dtype=torch.float64, requires_grad=True)
    ref, fused = gru(e)[1][0], fused_gru.last_state(gru, e)
    assert ("LastState" in type(fused.grad_fn).__name__) == built  # the C++ loops, or nn.GRU
    if built:
        assert fused._base is None  # a new tensor, not a view of a saved state
    assert torch.allclose(fused, ref, rtol=0, atol=1e-12)
    weights = torch.randn(rows, 4, dtype=torch.float64)
    inputs = [e, *gru.parameters()]
    g_ref = torch.autograd.grad((ref * weights).sum(), inputs)
    g_fused = torch.autograd.grad((fused * weights).sum(), inputs)
    for a, b in zip(g_ref, g_fused, strict=True):
        assert torch.allclose(a, b, rtol=1e-10, atol=1e-12)


def test_the_grus_function_passes_gradcheck(built):
    gru = _gru(torch.float64)
    e = torch.randn(2, 3, 5, dtype=torch.float64, requires_grad=True)
    if not built:  # the Python loops: the gradients of last_state through the input
        assert torch.autograd.gradcheck(lambda e: fused_gru.last_state(gru, e), (e,))
        return
    params = [p.detach().requires_grad_() for p in gru.parameters()]

    def last(e, wih, whh, bih, bhh):
        return fused_gru._LastState.apply(e, wih, bih, whh, bhh)

    assert torch.autograd.gradcheck(last, (e, *params))


def test_the_encoding_in_float32_is_the_same_on_both_paths(built, monkeypatch):
    rng = np.random.default_rng(0)
    stats = Normaliser(
        np.zeros(LAYOUT.dim, np.float32), np.ones(LAYOUT.dim, np.float32), rng.random(56) < 0.7
    )
    torch.manual_seed(0)
    model = CFModel(DEFAULT.model, stats)
    window = torch.randn(8, 12, LAYOUT.dim)
    encoded = {}
    for flag in ("1", "0"):
        monkeypatch.setenv(native.ENV, flag)
        assert (native.kernels() is not None) == (flag == "1" and built)  # each path taken
        u = model.encode(window)
        grads = torch.autograd.grad(u.square().sum(), list(model.confounder.parameters()))
        encoded[flag] = (u, grads)
    assert native.kernels() is None  # CFMODELS_NATIVE=0: the Python loops
    (u1, g1), (u0, g0) = encoded["1"], encoded["0"]
    assert torch.allclose(u1, u0, atol=1e-6)
    for a, b in zip(g1, g0, strict=True):
        assert torch.allclose(a, b, rtol=1e-4, atol=1e-5)


def test_a_source_that_does_not_build_says_why_in_one_line_and_falls_back(broken, tmp_path, capsys):
    assert native.build_dir(broken).is_relative_to(tmp_path / "cache")
    assert native.kernels() is None
    err = capsys.readouterr().err.strip().splitlines()
    assert len(err) == 2 and "building" in err[0]
    assert "could not be built" in err[1]
    why = "this source does not build" if native.compiler() else "no C++ compiler"
    assert why in err[1] and native.RETRY_ENV in err[1]
    gru = _gru(torch.float32)
    e = torch.randn(2, 3, 5)
    assert torch.equal(fused_gru.last_state(gru, e), gru(e)[1][0])  # nn.GRU itself
    assert native.kernels() is None and capsys.readouterr().err == ""  # said once


def test_a_failed_build_is_recorded_and_a_second_process_does_not_try_again(broken):
    assert native.kernels() is None
    record = native.build_dir(broken) / native.FAILED
    failure = jsonfile.read(record)
    assert failure["compiler"] == native.compiler()
    if native.compiler():
        assert failure["compiler_version"] and "\n" not in failure["compiler_version"]
    assert failure["torch"] == torch.__version__ and failure["python"].startswith("3.")
    assert len(failure["source_sha256"]) == 64
    assert failure["reason"] and "\n" not in failure["reason"]
    before = record.stat()
    start = time.monotonic()
    r = _kernels_elsewhere(broken)
    assert r.returncode == 0 and r.stdout.strip() == "False", r.stderr
    assert time.monotonic() - start < 60
    (line,) = _lines(r.stderr)  # no "building" line: it went straight to the Python loops
    assert "did not build here before" in line and failure["reason"] in line
    assert str(record) in line and f"{native.RETRY_ENV}=1" in line
    after = record.stat()  # not written again: no build was tried
    assert (after.st_ino, after.st_mtime_ns) == (before.st_ino, before.st_mtime_ns)


def test_another_compiler_or_the_retry_variable_builds_again(broken):
    assert native.kernels() is None
    record = native.build_dir(broken) / native.FAILED
    for env, change in (({}, "an older compiler 1.0"), ({native.RETRY_ENV: "1"}, None)):
        if change:  # as if the compiler had been upgraded since
            jsonfile.write(record, {**jsonfile.read(record), "compiler_version": change})
        before = record.stat().st_ino
        r = _kernels_elsewhere(broken, **env)
        assert r.stdout.strip() == "False", r.stderr
        building, failed = _lines(r.stderr)
        assert "building" in building and "could not be built" in failed
        assert record.stat().st_ino != before  # recorded afresh
        assert jsonfile.read(record)["compiler_version"] == native._toolchain()["compiler_version"]


def test_without_a_compiler_the_python_loops_run_and_a_line_says_so(broken, monkeypatch):
    monkeypatch.setenv("CXX", str(broken.parent / "no-such-c++"))
    assert native.compiler() is None
    assert native.kernels() is None
    r = _kernels_elsewhere(broken)
    (line,) = _lines(r.stderr)
    assert r.stdout.strip() == "False" and "no C++ compiler" in line and "no-such-c++" in line


def test_a_lock_left_by_torchs_killed_build_does_not_make_the_next_one_wait(broken):
    folder = native.build_dir(broken)
    folder.mkdir(parents=True)
    baton = FileBaton(str(folder / native.TORCH_LOCK))
    assert baton.try_acquire()  # taken as torch's build takes it, then never released:
    os.close(baton.fd)  # what a build killed meanwhile leaves
    r = _kernels_elsewhere(broken)  # torch alone would wait on it forever (timeout: 120 s)
    assert r.stdout.strip() == "False" and "could not be built" in _lines(r.stderr)[-1]
    assert not (folder / native.TORCH_LOCK).exists()
    assert (folder / native.FAILED).is_file()  # the build ran to its end


def test_a_build_lock_held_past_the_timeout_falls_back_in_one_line(broken, monkeypatch, capsys):
    folder = native.build_dir(broken)
    folder.mkdir(parents=True)
    hold = (
        "import sys, time; from pathlib import Path; from cfmodels import native\n"
        "with native.build_lock(Path(sys.argv[1]), 0):\n"
        "    print('held', flush=True); time.sleep(120)"
    )
    holder = subprocess.Popen(
        [sys.executable, "-c", hold, str(folder)], stdout=subprocess.PIPE, text=True
    )
    try:
        assert holder.stdout.readline().strip() == "held"  # another process is building
        monkeypatch.setenv(native.TIMEOUT_ENV, "0.5")
        start = time.monotonic()
        assert native.kernels() is None
        waited = time.monotonic() - start
    finally:
        holder.kill()
        holder.wait()
        holder.stdout.close()
    assert 0.5 <= waited < 30
    (line,) = _lines(capsys.readouterr().err)
    assert f"pid {holder.pid}" in line and "over 0.5 s" in line and native.TIMEOUT_ENV in line
    assert not (folder / native.FAILED).exists()  # not a failed build: the next run tries


def test_a_second_checkout_of_the_same_source_loads_the_built_extension(
    built, tmp_path, monkeypatch
):
    other = tmp_path / "checkout" / "fused.cpp"
    other.parent.mkdir()
    other.write_bytes(native.SOURCE.read_bytes())
    assert native.build_dir(other) == native.build_dir()  # same text: the same folder
    monkeypatch.setattr(native, "SOURCE", other)
    ext = native.kernels()
    assert (ext is not None) == built
    if built:
        assert (native.build_dir() / "fused.cpp").read_bytes() == other.read_bytes()


def test_a_cache_folder_that_cannot_be_written_falls_back_in_one_line(
    tmp_path, monkeypatch, capsys
):
    blocker = tmp_path / "cache"
    blocker.write_text("a file where the cache folder would be\n")
    monkeypatch.setenv("XDG_CACHE_HOME", str(blocker))
    monkeypatch.setenv(native.ENV, "1")
    assert native.kernels() is None
    (line,) = _lines(capsys.readouterr().err)
    assert "could not be built" in line and f"{native.ENV}=0" in line


def test_the_suite_builds_into_a_cache_of_its_own_shared_by_its_workers(tmp_path_factory):
    home, cache = Path(os.environ["HOME"]), Path(os.environ["XDG_CACHE_HOME"])
    base = tmp_path_factory.getbasetemp()
    run = base.parent if os.environ.get("PYTEST_XDIST_WORKER") else base
    assert home.parent == run and cache.is_relative_to(home)  # one for the run, all workers
    assert native.build_dir().is_relative_to(cache)


def test_only_a_failure_that_will_happen_again_is_recorded():
    compiler_error = "Error building extension 'x': fused.cpp:3:1: error: expected ';'"
    assert native._lasting(RuntimeError(compiler_error))
    assert native._lasting(RuntimeError("no C++ compiler: 'c++' is not on PATH"))
    assert not native._lasting(RuntimeError(compiler_error + "\nc++: fatal error: Killed signal"))
    assert not native._lasting(OSError(28, "No space left on device"))
    assert not native._lasting(ImportError("undefined symbol: x"))
