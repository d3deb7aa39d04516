"""The one-object rollout as one autograd function, its backward through time written out.

The same function as :meth:`CFModel.step` repeated (a one-object interaction network with U's
share fixed, a GRU cell, a linear delta on the predicted dims), and the same gradients up to
float rounding (tested against autograd in float64 and float32). Where autograd records every
small op of every step and replays them one by one, here each step's ops run unrecorded into
buffers allocated once per rollout, and each weight's gradient is one matmul over all steps and
rows instead of one per step. It runs once backward (no double backward). The steps run in C++
(:mod:`cfmodels.native`, the same math in a features-first layout) where that is built, else
from Python as below.

Per step, rows N, hidden H, dims D (``xa`` (N, 2H) holds the edge and node projections of x side
by side; every other intermediate is (N, H), the gates (N, 3H)):

    xa = x Wx^T + c                a = xa[:, :H], the node's x part xa[:, H:]
    r0 = relu(a), r1 = relu(r0 E1^T + e1), msg = relu(r1 E2^T + e2)
    r2 = relu(xa[:, H:] + msg Nm^T), dyn = relu(r2 N1^T + n1)
    gi = dyn Wih^T + bih, gh = h Whh^T + bhh, [r, z] = sigmoid(gi[:2H] + gh[:2H])
    n = tanh(gi[2H:] + r * gh[2H:]), h' = n + z * (h - n)
    x' = x + h' Wd^T + bd          (Wd, bd: the delta layer with its rows of unpredicted dims 0)
"""

from __future__ import annotations

from typing import NamedTuple

import torch
from torch.autograd.function import once_differentiable

from cfmodels import native
from cfmodels.gru_cell import Cell, summed_mm


def relu_grad(grad: torch.Tensor, out: torch.Tensor, into: torch.Tensor) -> None:
    """``into`` = grad where the ReLU's output ``out`` > 0, else 0 (autograd's own kernel)."""
    torch.ops.aten.threshold_backward.grad_input(grad, out, 0, grad_input=into)


class Weights(NamedTuple):
    """The rollout's weights, as :func:`rollout` takes them (shapes as in the module docstring:
    Wx (2H, D), c (N, 2H), E1/E2/Nm/N1 (H, H), Wih/Whh (3H, H), Wd (D, H))."""

    wx: torch.Tensor
    c: torch.Tensor
    e1: torch.Tensor
    e1b: torch.Tensor
    e2: torch.Tensor
    e2b: torch.Tensor
    nm: torch.Tensor
    n1: torch.Tensor
    n1b: torch.Tensor
    wih: torch.Tensor
    bih: torch.Tensor
    whh: torch.Tensor
    bhh: torch.Tensor
    wd: torch.Tensor
    bd: torch.Tensor


def rollout(x0: torch.Tensor, h0: torch.Tensor, w: Weights, steps: int) -> torch.Tensor:
    """x0 (N, D), h0 (N, H) -> the next ``steps`` states (N, steps, D)."""
    return _Rollout.apply(steps, x0, h0, *w)


class _Saved:
    """The forward's activations, (S, N, .) each (``xs``: S + 1 states), with views by step."""

    def __init__(self, x0: torch.Tensor, h0: torch.Tensor, steps: int) -> None:
        (rows, dim), hidden = x0.shape, h0.shape[1]
        new = x0.new_empty
        self.xs = new(steps + 1, rows, dim)
        self.xa = new(steps, rows, 2 * hidden)
        self.r0, self.r1, self.msg, self.r2, self.dyn = (new(steps, rows, hidden) for _ in range(5))
        self.xs[0] = x0
        self.cell = Cell(h0, steps)
        self.xs_ = self.xs.unbind(0)
        self.xa_ = self.xa.unbind(0)
        self.xa_e = self.xa[..., :hidden].unbind(0)
        self.xa_n = self.xa[..., hidden:].unbind(0)
        self.r0_, self.r1_, self.msg_, self.r2_, self.dyn_ = (
            b.unbind(0) for b in (self.r0, self.r1, self.msg, self.r2, self.dyn)
        )


def _forward(x0: torch.Tensor, h0: torch.Tensor, w: Weights, steps: int) -> _Saved:
    s = _Saved(x0, h0, steps)
    wx = w.wx.T
    e1 = w.e1.T
    e2 = w.e2.T
    nm = w.nm.T
    n1 = w.n1.T
    wih = w.wih.T
    whh = w.whh.T
    wd = w.wd.T
    hs = s.cell.h_
    for t in range(steps):
        torch.addmm(w.c, s.xs_[t], wx, out=s.xa_[t])
        torch.clamp_min(s.xa_e[t], 0, out=s.r0_[t])
        torch.clamp_min(torch.addmm(w.e1b, s.r0_[t], e1), 0, out=s.r1_[t])
        torch.clamp_min(torch.addmm(w.e2b, s.r1_[t], e2), 0, out=s.msg_[t])
        torch.clamp_min(torch.addmm(s.xa_n[t], s.msg_[t], nm), 0, out=s.r2_[t])
        torch.clamp_min(torch.addmm(w.n1b, s.r2_[t], n1), 0, out=s.dyn_[t])
        s.cell.forward(t, torch.addmm(w.bih, s.dyn_[t], wih), whh, w.bhh)
        torch.add(torch.addmm(s.xs_[t], hs[t + 1], wd), w.bd, out=s.xs[t + 1])
    return s


class _Rollout(torch.autograd.Function):
    @staticmethod
    def forward(
        ctx, steps: int, x0: torch.Tensor, h0: torch.Tensor, *weights: torch.Tensor
    ) -> torch.Tensor:
        w = Weights(*weights)
        ext = native.kernels()
        ctx.native = ext is not None
        ctx.save_for_backward(*w)
        if ext is not None:  # the states (N, S, D), a new tensor, then the saved buffers
            states, *ctx.saved = ext.rollout_forward(x0, h0, list(w), steps)
            return states
        ctx.saved = _forward(x0, h0, w, steps)
        # always a copy (never a view of the saved states, whatever N and S)
        return ctx.saved.xs[1:].transpose(0, 1).clone(memory_format=torch.contiguous_format)

    @staticmethod
    @once_differentiable
    def backward(ctx, grad: torch.Tensor) -> tuple:
        if ctx.native:
            ext = native.kernels()
            gx0, gh0, *grads = ext.rollout_backward(list(ctx.saved_tensors), ctx.saved, grad)
        else:
            w = Weights(*ctx.saved_tensors)
            gx0, gh0, grads = _backward(w, ctx.saved, grad.transpose(0, 1))
        return None, gx0, gh0, *grads


def _backward(
    w: Weights, s: _Saved, grad: torch.Tensor
) -> tuple[torch.Tensor, torch.Tensor, Weights]:
    """grad (S, N, D) of the states -> grads of x0 (N, D), h0 (N, H) and of each weight."""
    steps, rows, hidden = s.r0.shape
    new = s.r0.new_empty
    cell = s.cell
    g_xn = new(steps, rows, s.xs.shape[2])  # of x_{t+1}, all paths
    g_xa, g_p1, g_p2, g_p3 = new(steps, rows, 2 * hidden), *(new(s.r0.shape) for _ in range(3))
    gxn, gxa, gp1, gp2, gp3 = (b.unbind(0) for b in (g_xn, g_xa, g_p1, g_p2, g_p3))
    gxa_e = g_xa[..., :hidden].unbind(0)
    gxa_n = g_xa[..., hidden:].unbind(0)
    cell.grad_buffers()
    gx = torch.zeros_like(s.xs[0])
    gh = torch.zeros_like(cell.hs[0])
    for t in reversed(range(steps)):
        torch.add(gx, grad[t], out=gxn[t])
        gh = cell.backward(t, torch.addmm(gh, gxn[t], w.wd), w.whh)  # dL/dh_t
        relu_grad(cell.gi_[t] @ w.wih, s.dyn_[t], gp3[t])
        relu_grad(gp3[t] @ w.n1, s.r2_[t], gxa_n[t])
        relu_grad(gxa_n[t] @ w.nm, s.msg_[t], gp2[t])
        relu_grad(gp2[t] @ w.e2, s.r1_[t], gp1[t])
        relu_grad(gp1[t] @ w.e1, s.r0_[t], gxa_e[t])
        gx = torch.addmm(gxn[t], gxa[t], w.wx)  # dL/dx_t
    return gx, gh, _weight_grads(s, g_xn, g_xa, g_p1, g_p2, g_p3)


def _weight_grads(
    s: _Saved,
    g_xn: torch.Tensor,
    g_xa: torch.Tensor,
    g_p1: torch.Tensor,
    g_p2: torch.Tensor,
    g_p3: torch.Tensor,
) -> Weights:
    """Each weight's gradient as one matmul over every step and row, from the gradients (S, N, .)
    of x_{t+1} (all paths), of xa, and of the edge's and node's hidden pre-activations."""
    hidden = s.r0.shape[2]
    g_gi = s.cell.g_gi
    hs = s.cell.hs
    g_whh, g_bhh = s.cell.hidden_grads()
    return Weights(
        wx=summed_mm(g_xa, s.xs[:-1]),
        c=g_xa.sum(0),
        e1=summed_mm(g_p1, s.r0),
        e1b=g_p1.sum((0, 1)),
        e2=summed_mm(g_p2, s.r1),
        e2b=g_p2.sum((0, 1)),
        nm=summed_mm(g_xa[..., hidden:], s.msg),
        n1=summed_mm(g_p3, s.r2),
        n1b=g_p3.sum((0, 1)),
        wih=summed_mm(g_gi, s.dyn),
        bih=g_gi.sum((0, 1)),
        whh=g_whh,
        bhh=g_bhh,
        wd=summed_mm(g_xn, hs[1:]),
        bd=g_xn.sum((0, 1)),
    )
