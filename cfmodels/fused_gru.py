"""The encoder's GRU over a window, its last state only, through the C++ loops.

The same function and gradients as ``nn.GRU`` (one layer, batch first) taking the last state,
up to float rounding (tests/cfmodels/test_native.py). The input's share of every step's gates is
computed for all steps at once (as ``nn.GRU`` does), the steps run in C++
(:mod:`cfmodels.native`), and the backward through time is written out, each weight's gradient
one batched matmul. Where the C++ loops are not available this is ``nn.GRU`` itself.

Shapes: e (N, T, H_in) -> the last state (N, H).
"""

from __future__ import annotations

import torch
from torch import nn
from torch.autograd.function import once_differentiable

from cfmodels import native


def last_state(gru: nn.GRU, e: torch.Tensor) -> torch.Tensor:
    """The GRU's state after the last of T steps from zeros: e (N, T, H_in) -> (N, H)."""
    plain = gru.num_layers == 1 and not gru.bidirectional and gru.bias and gru.batch_first
    if not plain or native.kernels() is None:
        return gru(e)[1][0]
    return _LastState.apply(e, gru.weight_ih_l0, gru.bias_ih_l0, gru.weight_hh_l0, gru.bias_hh_l0)


class _LastState(torch.autograd.Function):
    @staticmethod
    def forward(ctx, e, wih, bih, whh, bhh) -> torch.Tensor:  # noqa: ANN001
        last, *ctx.saved = native.kernels().gru_forward(e, wih, bih, whh, bhh)
        ctx.save_for_backward(wih, whh)
        return last

    @staticmethod
    @once_differentiable
    def backward(ctx, grad: torch.Tensor) -> tuple:
        return tuple(native.kernels().gru_backward(ctx.saved, grad, *ctx.saved_tensors))
