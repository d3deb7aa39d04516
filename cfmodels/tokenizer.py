"""The structured-observation tokenizer: flat observations to one token per object.

A token is CoPhy's node: the robot block, then that object's features, then its goal's features
(28 + 17 + 11 = 56 for pushing, picking and each of stacking2's K = 2 blocks), then what every
token carries (pick_and_place's obstacle: 67 values, K = 1; reaching: the robot and its three
fingertip goals, 37). The index map is built from the named layout's blocks and their owners
(:mod:`cfdata.data.task_layouts`), never from hard-coded offsets.
"""

from __future__ import annotations

import torch
from torch import nn

from cfdata.data.layout import LAYOUT, ObservationLayout


def token_index(layout: ObservationLayout = LAYOUT) -> torch.Tensor:
    """(K, Dt) long: the flat indices gathered into each object's token: the blocks object k
    owns and the blocks every token carries (the robot, a fixed obstacle), in flat order.

    Example:
        >>> from cfdata.data.task_layouts import layout_for
        >>> from cfmodels.tokenizer import token_index
        >>> index = token_index(layout_for("stacking2"))
        >>> index.shape, index[1, 28].item(), index[1, 45].item()
        (torch.Size([2, 56]), 45, 73)
    """
    rows: list[list[int]] = [[] for _ in range(layout.objects)]
    offset = 0
    for block in layout.blocks:
        span = range(offset, offset + block.width)
        for k, row in enumerate(rows):
            if block.owner is None or block.owner == k:
                row.extend(span)
        offset += block.width
    if len({len(r) for r in rows}) != 1:
        raise ValueError(f"the objects' tokens differ in width: {[len(r) for r in rows]}")
    return torch.tensor(rows, dtype=torch.long)


class Tokenizer(nn.Module):
    """Flat (..., D) to tokens (..., K, Dt) and token deltas back to flat (..., D).

    Values copied into several tokens (the robot block when K > 1) are averaged on the way back.

    Example:
        >>> import torch
        >>> from cfmodels.tokenizer import Tokenizer
        >>> tok = Tokenizer()
        >>> tok(torch.zeros(4, 30, 56)).shape
        torch.Size([4, 30, 1, 56])
    """

    def __init__(self, layout: ObservationLayout = LAYOUT) -> None:
        super().__init__()
        index = token_index(layout)
        counts = torch.zeros(layout.dim).index_add_(0, index.flatten(), torch.ones(index.numel()))
        self.register_buffer("index", index, persistent=False)
        self.register_buffer("counts", counts.clamp(min=1), persistent=False)
        self.objects, self.token_dim = index.shape
        self.dim = layout.dim
        #: One token holding every value in order (pushing, picking): both maps are the identity.
        self.identity = bool(
            index.shape == (1, layout.dim) and torch.equal(index[0], torch.arange(layout.dim))
        )

    def forward(self, x: torch.Tensor) -> torch.Tensor:
        """(..., D) -> (..., K, Dt)."""
        return x.unsqueeze(-2) if self.identity else x[..., self.index]

    def merge(self, tokens: torch.Tensor) -> torch.Tensor:
        """(..., K, Dt) -> (..., D), averaging values that several tokens carry."""
        if self.identity:
            return tokens.squeeze(-2)
        flat = tokens.flatten(-2)
        out = flat.new_zeros((*flat.shape[:-1], self.dim))
        out.index_add_(-1, self.index.flatten(), flat)
        return out / self.counts
