import importlib.util
from pathlib import Path

import numpy as np
import pytest
import torch

from cfdata.data.layout import LAYOUT
from cfmodels.config import DEFAULT, PAPER
from cfmodels.model import CFModel
from cfmodels.normaliser import Normaliser

T, N = 7, 5


@pytest.fixture
def windows():
    rng = np.random.default_rng(0)
    ab = rng.normal(size=(N, T, LAYOUT.dim)).astype(np.float32)
    ab[:, :, LAYOUT.slice("goal_block.size")] = 0.5  # constant within every window
    d = rng.normal(size=(N, T - 1, LAYOUT.dim)).astype(np.float32)
    d[:, :, LAYOUT.slice("goal_block.size")] = 0.5
    return ab, ab[:, 0].copy(), d


def build(cfg, windows):
    torch.manual_seed(0)
    return CFModel(cfg.model, Normaliser.fit(*windows, scale=cfg.model.normalise))


@pytest.mark.parametrize("cfg", [PAPER, DEFAULT], ids=["paper", "default"])
def test_shapes(cfg, windows):
    model = build(cfg, windows)
    ab, c, _ = (torch.as_tensor(a) for a in windows)
    pred, u = model(ab, c)
    assert pred.shape == (N, T - 1, LAYOUT.dim)
    assert u.shape == (N, 1, cfg.model.hidden)
    assert torch.isfinite(pred).all()


def test_paper_preset_has_the_reference_size(windows):
    params = sum(p.numel() for p in build(PAPER, windows).parameters())
    assert 45_000 < params < 52_000  # the reference model had about 48.5k


def test_default_keeps_constant_dims_at_c(windows):
    model = build(DEFAULT, windows)
    ab, c, _ = (torch.as_tensor(a) for a in windows)
    pred, _ = model(ab, c)
    size = LAYOUT.slice("goal_block.size")
    assert torch.allclose(pred[:, :, size], c[:, None, size])
    moving = LAYOUT.slice("tool_block.cartesian_position")
    assert not torch.allclose(pred[:, :, moving], c[:, None, moving])


def _stepwise():
    """``benchmarks/stepwise.py``: the batch-1 loop, with the GRU unrolled by hand."""
    path = Path(__file__).resolve().parents[2] / "benchmarks" / "stepwise.py"
    spec = importlib.util.spec_from_file_location("stepwise", path)
    module = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(module)
    return module


@pytest.mark.parametrize("cfg", [PAPER, DEFAULT], ids=["paper", "default"])
def test_stepwise_loop_gives_the_vectorised_result(cfg, windows):
    stepwise = _stepwise()
    model = build(cfg, windows).eval()
    ab, c, _ = (torch.as_tensor(a) for a in windows)
    with torch.no_grad():
        batched, u = model(ab, c)
        for i in range(N):
            assert torch.allclose(stepwise.encode(model, ab[i]), u[i : i + 1], atol=1e-5)
            assert torch.allclose(stepwise.forward(model, ab[i], c[i]), batched[i], atol=1e-5)


def test_a_one_object_network_gives_what_its_pairwise_form_gives():
    """K = 1: the pair (x, x) as one matmul of the summed weights, and U's share of the first
    layers computed once (``fixed``), are the same function as the pairwise form."""
    from cfmodels.network import InteractionNetwork

    torch.manual_seed(0)
    net = InteractionNetwork(20, 16)
    x, u = torch.randn(6, 1, 12), torch.randn(6, 1, 8)
    inp = torch.cat([x, u], dim=-1)
    pairwise = net.node(torch.cat([inp, net.edge(torch.cat([inp, inp], dim=-1))], dim=-1))
    assert torch.allclose(net(inp), pairwise, atol=1e-6)
    assert torch.allclose(net(x, net.fixed(u)), pairwise, atol=1e-6)
