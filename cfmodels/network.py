"""Building blocks of the CF model: MLPs and CoPhy's interaction network."""

from __future__ import annotations

from typing import NamedTuple

import torch
import torch.nn.functional as F
from torch import nn


def mlp(sizes: list[int], last_activation: bool = True) -> nn.Sequential:
    """ReLU MLP through ``sizes``; ReLU after the last layer too unless ``last_activation`` is
    False."""
    layers: list[nn.Module] = []
    for i, (a, b) in enumerate(zip(sizes[:-1], sizes[1:], strict=True)):
        layers.append(nn.Linear(a, b))
        if last_activation or i < len(sizes) - 2:
            layers.append(nn.ReLU())
    return nn.Sequential(*layers)


class InteractionNetwork(nn.Module):
    """One round of message passing between the K object tokens.

    Edge MLP on [x_j, x_i] for every ordered pair (self included, as in the reference), mean over
    senders, node MLP on [x_i, e_i]. Vectorised over any leading dims.

    Shapes: x (..., K, d_in) -> (..., K, hidden).
    """

    def __init__(self, d_in: int, hidden: int) -> None:
        super().__init__()
        self.d_in = d_in
        self.edge = mlp([2 * d_in, hidden, hidden, hidden])
        self.node = mlp([d_in + hidden, hidden, hidden])

    def fixed(self, c: torch.Tensor) -> Fixed:
        """For one object whose last input features ``c`` (..., 1, C) stay the same over many
        calls (U over a rollout): their share of the first edge and node layers, computed once.
        The calls then pass the other features only: ``forward(x, fixed)``, x (..., 1, d_in - C).
        """
        first = self.edge[0]
        node = self.node[0]
        d = self.d_in
        n = d - c.shape[-1]
        w = self._pair_weight()
        edge_c = F.linear(c, w[:, n:], first.bias)
        node_c = F.linear(c, node.weight[:, n:d], node.bias)
        return Fixed(w[:, :n], edge_c, node.weight[:, :n], node.weight[:, d:], node_c)

    def _pair_weight(self) -> torch.Tensor:
        """The first edge layer's weights for a pair (x, x): [x, x] W^T = x (W_j + W_i)^T."""
        w = self.edge[0].weight
        return w[:, : self.d_in] + w[:, self.d_in :]

    def forward(self, x: torch.Tensor, fixed: Fixed | None = None) -> torch.Tensor:
        k = x.shape[-2]
        if fixed is not None:  # one object; x without its fixed features (see :meth:`fixed`)
            messages = self.edge[1:](F.linear(x, fixed.edge_x) + fixed.edge_c)
            z = F.linear(x, fixed.node_x) + F.linear(messages, fixed.node_m) + fixed.node_c
            return self.node[1:](z)
        if k == 1:  # one object: its one pair is (x, x)
            h = F.linear(x, self._pair_weight(), self.edge[0].bias)
            messages = self.edge[1:](h)  # the mean over one sender is that sender
            return self.node(torch.cat([x, messages], dim=-1))
        return self.pairwise(x)

    def pairwise(self, x: torch.Tensor) -> torch.Tensor:
        """The general form, for any K: every ordered pair through the edge MLP, the mean over
        senders. x (..., K, d_in) -> (..., K, hidden)."""
        k = x.shape[-2]
        senders = x.unsqueeze(-3).expand(*x.shape[:-2], k, k, x.shape[-1])  # [..., i, j] = x_j
        receivers = x.unsqueeze(-2).expand_as(senders)  # [..., i, j] = x_i
        messages = self.edge(torch.cat([senders, receivers], dim=-1)).mean(dim=-2)
        return self.node(torch.cat([x, messages], dim=-1))


class Fixed(NamedTuple):
    """What :meth:`InteractionNetwork.fixed` computes once: the first edge layer's weights of
    the varying features (H, n) and the fixed features' share with its bias (..., 1, H); the
    first node layer's weights of the varying features (H, n) and of the messages (H, H), and
    the fixed features' share with its bias (..., 1, H)."""

    edge_x: torch.Tensor
    edge_c: torch.Tensor
    node_x: torch.Tensor
    node_m: torch.Tensor
    node_c: torch.Tensor
