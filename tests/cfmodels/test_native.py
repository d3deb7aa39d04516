"""The C++ loops (cfmodels.native): the encoder's GRU against nn.GRU, the build's fallback."""

from __future__ import annotations

import numpy as np
import pytest
import torch

from cfdata.format.layout import LAYOUT
from cfmodels import fused_gru, native
from cfmodels.config import DEFAULT
from cfmodels.model import CFModel
from cfmodels.normaliser import Normaliser


@pytest.fixture
def built(monkeypatch):
    monkeypatch.setenv(native.ENV, "1")
    assert native.kernels() is not None  # a compiler and ninja are on this machine


def _gru(dtype) -> torch.nn.GRU:
    torch.manual_seed(0)
    return torch.nn.GRU(5, 4, batch_first=True).to(dtype)


@pytest.mark.parametrize(("rows", "steps"), [(1, 1), (3, 1), (1, 7), (6, 9)])
def test_the_grus_last_state_and_gradients_are_nn_grus(built, rows, steps):
    gru = _gru(torch.float64)
    e = torch.randn(rows, steps, 5, dtype=torch.float64, requires_grad=True)
    ref, fused = gru(e)[1][0], fused_gru.last_state(gru, e)
    assert fused.grad_fn is not None and "LastState" in type(fused.grad_fn).__name__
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
    params = [p.detach().requires_grad_() for p in gru.parameters()]

    def last(e, wih, whh, bih, bhh):
        return fused_gru._LastState.apply(e, wih, bih, whh, bhh)

    assert torch.autograd.gradcheck(last, (e, *params))


def test_the_encoding_in_float32_is_the_same_on_both_paths(monkeypatch):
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
        assert (native.kernels() is not None) == (flag == "1")  # each path really taken
        u = model.encode(window)
        grads = torch.autograd.grad(u.square().sum(), list(model.confounder.parameters()))
        encoded[flag] = (u, grads)
    assert native.kernels() is None  # CFMODELS_NATIVE=0: the Python loops
    (u1, g1), (u0, g0) = encoded["1"], encoded["0"]
    assert torch.allclose(u1, u0, atol=1e-6)
    for a, b in zip(g1, g0, strict=True):
        assert torch.allclose(a, b, rtol=1e-4, atol=1e-5)


def test_a_source_that_does_not_build_says_why_in_one_line_and_falls_back(
    tmp_path, monkeypatch, capsys
):
    broken = tmp_path / "fused.cpp"
    broken.write_text("#error this source does not build\n")
    monkeypatch.setattr(native, "SOURCE", broken)
    monkeypatch.setenv("XDG_CACHE_HOME", str(tmp_path / "cache"))
    monkeypatch.setenv(native.ENV, "1")
    assert native.build_dir(broken).is_relative_to(tmp_path / "cache")
    assert native.kernels() is None
    err = capsys.readouterr().err.strip().splitlines()
    assert len(err) == 2 and "building" in err[0]
    assert "could not be built" in err[1] and "this source does not build" in err[1]
    gru = _gru(torch.float32)
    e = torch.randn(2, 3, 5)
    assert torch.equal(fused_gru.last_state(gru, e), gru(e)[1][0])  # nn.GRU itself
    assert native.kernels() is None and capsys.readouterr().err == ""  # said once


def test_a_second_checkout_of_the_same_source_loads_the_built_extension(tmp_path, monkeypatch):
    other = tmp_path / "checkout" / "fused.cpp"
    other.parent.mkdir()
    other.write_bytes(native.SOURCE.read_bytes())
    assert native.build_dir(other) == native.build_dir()  # same text: the same folder
    monkeypatch.setattr(native, "SOURCE", other)
    monkeypatch.setenv(native.ENV, "1")
    ext = native.kernels()
    assert ext is not None and (native.build_dir() / "fused.cpp").read_bytes() == other.read_bytes()


def test_a_cache_folder_that_cannot_be_written_falls_back_in_one_line(
    tmp_path, monkeypatch, capsys
):
    blocker = tmp_path / "cache"
    blocker.write_text("a file where the cache folder would be\n")
    monkeypatch.setenv("XDG_CACHE_HOME", str(blocker))
    monkeypatch.setenv(native.ENV, "1")
    assert native.kernels() is None
    err = capsys.readouterr().err.strip().splitlines()
    assert len(err) == 2 and "could not be built" in err[1]
