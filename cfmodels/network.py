"""Building blocks of the CF model: MLPs and CoPhy's interaction network."""

from __future__ import annotations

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
        self.edge = mlp([2 * d_in, hidden, hidden, hidden])
        self.node = mlp([d_in + hidden, hidden, hidden])

    def forward(self, x: torch.Tensor) -> torch.Tensor:
        k = x.shape[-2]
        if k == 1:  # one object: its one pair is (x, x), and [x, x] W^T = x (W_j + W_i)^T
            first, d = self.edge[0], x.shape[-1]
            h = F.linear(x, first.weight[:, :d] + first.weight[:, d:], first.bias)
            messages = self.edge[1:](h)  # the mean over one sender is that sender
            return self.node(torch.cat([x, messages], dim=-1))
        senders = x.unsqueeze(-3).expand(*x.shape[:-2], k, k, x.shape[-1])  # [..., i, j] = x_j
        receivers = x.unsqueeze(-2).expand_as(senders)  # [..., i, j] = x_i
        messages = self.edge(torch.cat([senders, receivers], dim=-1)).mean(dim=-2)
        return self.node(torch.cat([x, messages], dim=-1))
