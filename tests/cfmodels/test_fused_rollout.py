"""The fused rollout against the op-by-op step it replaces: the same function, the same grads,
on both of its paths (the C++ loops of cfmodels.native, and the Python loops)."""

from __future__ import annotations

import warnings

import numpy as np
import pytest
import torch

from cfdata.data.layout import LAYOUT
from cfmodels import fused_rollout, native
from cfmodels.config import DEFAULT
from cfmodels.model import CFModel
from cfmodels.normaliser import Normaliser


@pytest.fixture(params=["native", "python"], autouse=True)
def path(request, monkeypatch) -> str:
    """Every test here runs on both paths; the C++ one must build where a C++ compiler is found
    (where none is, both runs check the Python loops, and a warning says so)."""
    monkeypatch.setenv(native.ENV, "1" if request.param == "native" else "0")
    if request.param == "native" and native.compiler() is None:
        assert native.kernels() is None
        warnings.warn(
            "no C++ compiler: the native path runs the Python loops", RuntimeWarning, stacklevel=1
        )
        return "python"
    assert (native.kernels() is not None) == (request.param == "native")
    return request.param


def _model(cfg) -> CFModel:
    rng = np.random.default_rng(0)
    moving = rng.random(LAYOUT.dim) < 0.6  # some dims are not predicted
    stats = Normaliser(
        rng.normal(size=LAYOUT.dim).astype(np.float32),
        (0.5 + rng.random(LAYOUT.dim)).astype(np.float32),
        moving,
    )
    torch.manual_seed(0)
    return CFModel(cfg.model, stats).double()


def _op_by_op(model: CFModel, start, u, steps: int) -> torch.Tensor:
    """The rollout as CFModel.step computes it, every op recorded by autograd."""
    x = model.normalise(start)
    h = x.new_zeros(len(x), model.cfg.hidden)
    out = []
    for _ in range(steps):
        x, h = model.step(x, u, h)
        out.append(x)
    return torch.stack(out, dim=1)


def test_the_default_models_rollout_is_fused_and_gives_the_same_values_and_gradients():
    model = _model(DEFAULT)
    assert model.tok.identity and model.stability is None  # the fused path is taken
    torch.manual_seed(1)
    start = torch.randn(6, LAYOUT.dim, dtype=torch.float64, requires_grad=True)
    u = torch.randn(6, 1, DEFAULT.model.hidden, dtype=torch.float64, requires_grad=True)
    weights = torch.randn(6, 5, LAYOUT.dim, dtype=torch.float64)  # a loss touching every output
    inputs = [start, u, *model.parameters()]
    ref = _op_by_op(model, start, u, 5)
    fused = model.rollout_z(start, u, 5)
    assert torch.allclose(fused, ref, rtol=0, atol=1e-12)
    g_ref = torch.autograd.grad((ref * weights).sum(), inputs, allow_unused=True)
    g_fused = torch.autograd.grad((fused * weights).sum(), inputs, allow_unused=True)
    names = ["start", "u", *(n for n, _ in model.named_parameters())]
    compared = 0
    for name, a, b in zip(names, g_ref, g_fused, strict=True):
        assert (a is None) == (b is None), name
        if a is not None:
            assert torch.allclose(a, b, rtol=1e-10, atol=1e-12), name
            compared += 1
    assert compared > 10  # the dynamics, the cell and the delta layer all had gradients


def test_the_fused_function_passes_gradcheck():
    torch.manual_seed(2)
    n, d, h = 3, 4, 2

    def t(*shape):
        return torch.randn(*shape, dtype=torch.float64, requires_grad=True)

    w = fused_rollout.Weights(
        t(2 * h, d),
        t(n, 2 * h),
        t(h, h),
        t(h),
        t(h, h),
        t(h),
        t(h, h),
        t(h, h),
        t(h),
        t(3 * h, h),
        t(3 * h),
        t(3 * h, h),
        t(3 * h),
        t(d, h),
        t(d),
    )
    x0, h0 = t(n, d), t(n, h)
    assert torch.autograd.gradcheck(
        lambda *a: fused_rollout.rollout(*a[:2], a[2:], 3), (x0, h0, *w)
    )


@pytest.mark.parametrize(("rows", "steps"), [(1, 1), (1, 6), (5, 1)])
def test_one_row_or_one_step_in_float32_as_training_runs_it(rows, steps):
    model = _model(DEFAULT).float()
    start = torch.randn(rows, LAYOUT.dim, requires_grad=True)
    u = torch.randn(rows, 1, DEFAULT.model.hidden, requires_grad=True)
    fused, ref = model.rollout_z(start, u, steps), _op_by_op(model, start, u, steps)
    assert fused.shape == (rows, steps, LAYOUT.dim) and fused._base is None  # not a view
    assert torch.allclose(fused, ref, atol=1e-5)
    g_fused = torch.autograd.grad(fused.square().sum(), [u, *model.cell.parameters()])
    g_ref = torch.autograd.grad(ref.square().sum(), [u, *model.cell.parameters()])
    for a, b in zip(g_fused, g_ref, strict=True):
        assert torch.allclose(a, b, rtol=1e-4, atol=1e-5)


def test_a_rollout_without_gradients_gives_the_same_prediction():
    model = _model(DEFAULT)
    start = torch.randn(4, LAYOUT.dim, dtype=torch.float64)
    u = torch.randn(4, 1, DEFAULT.model.hidden, dtype=torch.float64)
    with torch.no_grad():
        assert torch.allclose(model.rollout_z(start, u, 7), _op_by_op(model, start, u, 7))
