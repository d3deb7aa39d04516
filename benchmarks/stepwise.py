"""The reference's way of running the CF model: one triplet, one time step at a time.

Same modules and weights as :class:`~cfmodels.model.CFModel`, with the encoder's GRU unrolled by
hand: the batch-1 loop ``bench_fit.py`` measures against, and a check of the vectorised code
(``tests/cfmodels/test_model.py``: both give the same predictions).
"""

from __future__ import annotations

import torch

from cfmodels.model import CFModel


def gru_cell(gru: torch.nn.GRU, x: torch.Tensor, h: torch.Tensor) -> torch.Tensor:
    """One step of layer 0 of ``gru`` (x (N, H_in), h (N, H)), with its own weights."""
    gi = x @ gru.weight_ih_l0.T + gru.bias_ih_l0
    gh = h @ gru.weight_hh_l0.T + gru.bias_hh_l0
    ir, iz, in_ = gi.chunk(3, dim=-1)
    hr, hz, hn = gh.chunk(3, dim=-1)
    r, z = torch.sigmoid(ir + hr), torch.sigmoid(iz + hz)
    n = torch.tanh(in_ + r * hn)
    return (1 - z) * n + z * h


def encode(model: CFModel, ab: torch.Tensor) -> torch.Tensor:
    """One raw window (T, D) -> U (1, K, H), one time step at a time."""
    h = ab.new_zeros(model.objects, model.cfg.hidden)
    for x in ab:
        e = model.encoder(model.tok(model.normalise(x)))  # (K, H)
        h = gru_cell(model.confounder, e, h)
    return h[None]


def forward(model: CFModel, ab: torch.Tensor, c: torch.Tensor) -> torch.Tensor:
    """One triplet: AB (T, D), C (D,) -> predicted D (T-1, D), raw units."""
    u = encode(model, ab)
    x = model.normalise(c)[None]
    h = x.new_zeros(model.objects, model.cfg.hidden)
    out = []
    for _ in range(len(ab) - 1):
        x, h = model.step(x, u, h)
        out.append(x[0])
    return model.denormalise(torch.stack(out))
