"""A GRU cell stepped forward and back by hand, for :mod:`cfmodels.fused_rollout`.

The same function and gradients as ``torch.nn.GRUCell`` (PyTorch's gate order r, z, n) up to
float rounding (tested through the rollout, in float64). Per step, rows N, hidden H (``gi``: the
input's share of the gates, bias included):

    gh = h Whh^T + bhh, [r, z] = sigmoid(gi[:2H] + gh[:2H])
    n = tanh(gi[2H:] + r * gh[2H:]), h' = n + z * (h - n)
"""

from __future__ import annotations

import torch

_aten = torch.ops.aten


class Cell:
    """A GRU cell's saved activations over ``steps`` steps, and one step forward or back.

    Buffers (S, N, .): the states ``hs`` (S + 1, N, H), ``rz`` (N, 2H: its r and z gates),
    ``ghn`` (the hidden share of the n gate), ``n``, ``hn`` (h - n), each (N, H); after
    :meth:`grad_buffers`, the gradients of each step's gate inputs ``g_gi`` (S, N, 3H; of gi) and
    ``g_gh`` (of gh), filled by :meth:`backward`.
    """

    def __init__(self, h0: torch.Tensor, steps: int) -> None:
        rows, hidden = h0.shape
        new = h0.new_empty
        self.hidden = hidden
        self.hs = new(steps + 1, rows, hidden)
        self.rz = new(steps, rows, 2 * hidden)
        self.ghn, self.n, self.hn = (new(steps, rows, hidden) for _ in range(3))
        self.hs[0] = h0
        self.g_gi: torch.Tensor | None = None  # (S, N, 3H), set by grad_buffers
        self.g_gh: torch.Tensor | None = None
        self._views()

    def _views(self) -> None:
        """Per-step views of every buffer (indexing one step at a time costs an op each)."""
        h = self.hidden
        self.h_ = self.hs.unbind(0)
        self.rz_ = self.rz.unbind(0)
        self.ghn_ = self.ghn.unbind(0)
        self.n_ = self.n.unbind(0)
        self.hn_ = self.hn.unbind(0)
        self.r_ = self.rz[..., :h].unbind(0)
        self.z_ = self.rz[..., h:].unbind(0)

    def forward(self, t: int, gi: torch.Tensor, whh_t: torch.Tensor, bhh: torch.Tensor) -> None:
        """Step ``t``: gi (N, 3H), ``whh_t`` = Whh^T; writes h_{t+1} into ``hs``."""
        two = 2 * self.hidden
        h = self.h_[t]
        gh = torch.addmm(bhh, h, whh_t)
        torch.sigmoid(gi[:, :two] + gh[:, :two], out=self.rz_[t])
        self.ghn_[t].copy_(gh[:, two:])
        torch.tanh(torch.addcmul(gi[:, two:], self.r_[t], self.ghn_[t]), out=self.n_[t])
        torch.sub(h, self.n_[t], out=self.hn_[t])
        torch.addcmul(self.n_[t], self.z_[t], self.hn_[t], out=self.hs[t + 1])

    def grad_buffers(self) -> None:
        """Allocate ``g_gi`` and ``g_gh`` and their views by step (before the backward)."""
        steps, rows, h = self.n.shape
        self.g_gi, self.g_gh = (self.n.new_empty(steps, rows, 3 * h) for _ in range(2))
        parts = (slice(None, h), slice(h, 2 * h), slice(2 * h, None), slice(None, 2 * h))
        self.gi_r, self.gi_z, self.gi_n, self.gi_rz = (self.g_gi[..., p].unbind(0) for p in parts)
        self.gg_n = self.g_gh[..., 2 * h :].unbind(0)
        self.gg_rz = self.g_gh[..., : 2 * h].unbind(0)
        self.gi_ = self.g_gi.unbind(0)
        self.gg_ = self.g_gh.unbind(0)

    def backward(self, t: int, gh: torch.Tensor, whh: torch.Tensor) -> torch.Tensor:
        """gh = dL/dh_{t+1} (N, H) -> dL/dh_t through step ``t``; fills ``g_gi[t]`` and
        ``g_gh[t]`` (call :meth:`grad_buffers` first)."""
        gh_prev = gh * self.z_[t]
        torch.mul(gh, self.hn_[t], out=self.gi_z[t])
        _aten.tanh_backward.grad_input(gh - gh_prev, self.n_[t], grad_input=self.gi_n[t])
        torch.mul(self.gi_n[t], self.ghn_[t], out=self.gi_r[t])
        _aten.sigmoid_backward.grad_input(self.gi_rz[t], self.rz_[t], grad_input=self.gi_rz[t])
        self.gg_rz[t].copy_(self.gi_rz[t])
        torch.mul(self.gi_n[t], self.r_[t], out=self.gg_n[t])
        return torch.addmm(gh_prev, self.gg_[t], whh)

    def hidden_grads(self) -> tuple[torch.Tensor, torch.Tensor]:
        """The gradients of Whh and bhh over every step (after the backward)."""
        return summed_mm(self.g_gh, self.hs[:-1]), self.g_gh.sum((0, 1))


def summed_mm(g: torch.Tensor, a: torch.Tensor) -> torch.Tensor:
    """Sum over steps and rows of g^T a: g (S, N, O), a (S, N, I) -> (O, I)."""
    return g.flatten(0, 1).T @ a.flatten(0, 1)
