"""The structured-observation tokenizer: flat observations to one token per object.

A token is CoPhy's node: the robot block, then that object's features, then its goal's features
(28 + 17 + 11 = 56 for pushing and picking, K = 1 object). The index map is built from the named
layout in :mod:`cfdata.data.layout`, never from hard-coded offsets.
"""

from __future__ import annotations

import torch
from torch import nn

from cfdata.data.layout import LAYOUT, ObservationLayout


def token_index(layout: ObservationLayout = LAYOUT) -> torch.Tensor:
    """(K, Dt) long: the flat indices gathered into each object's token."""
    starts: dict[str, list[int]] = {}
    offset = 0
    for block in layout.blocks:
        starts.setdefault(block.prefix, []).append(offset)
        offset += block.width
    widths = {b.prefix: b.width for b in layout.blocks}
    robot, *rest = dict.fromkeys(b.prefix for b in layout.blocks)
    objects = starts[rest[0]]
    goals = starts[rest[1]]
    rows = []
    for obj, goal in zip(objects, goals, strict=True):
        rows.append(
            [*range(starts[robot][0], starts[robot][0] + widths[robot])]
            + [*range(obj, obj + widths[rest[0]])]
            + [*range(goal, goal + widths[rest[1]])]
        )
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
