"""The training objective: prediction of D, and the label-free terms that shape U."""

from __future__ import annotations

import torch
import torch.nn.functional as F

from cfmodels.config import LossConfig
from cfmodels.model import CFModel


def masked_mse(pred: torch.Tensor, target: torch.Tensor, mask: torch.Tensor) -> torch.Tensor:
    """Mean squared error over the dims where ``mask`` (D,) is 1; pred, target (..., D)."""
    err = (pred - target).square() * mask
    return err.sum() / (mask.sum() * err[..., 0].numel())


def info_nce(a: torch.Tensor, b: torch.Tensor, temperature: float) -> torch.Tensor:
    """Symmetric InfoNCE between paired rows of a, b (B, E): row i of a matches row i of b."""
    a, b = F.normalize(a, dim=-1), F.normalize(b, dim=-1)
    logits = a @ b.T / temperature
    labels = torch.arange(len(a), device=a.device)
    return 0.5 * (F.cross_entropy(logits, labels) + F.cross_entropy(logits.T, labels))


class Objective(torch.nn.Module):
    """Loss of one batch (AB (B, T, D), C (B, D), D (B, T-1, D), raw units) and its terms.

    - ``d``: MSE of the rollout from C against D in model units, over all dims (``dims="all"``,
      the paper's MSE / 56) or over the moving dims.
    - ``b``: the same rollout run from A with the same U, against B (``reconstruct_b``).
    - ``nce``: InfoNCE between a projection of U(AB) and of U(CD), CD = C followed by D: the two
      windows of a triplet share its confounders (``contrastive``).

    The two encodings and the two rollouts each run as one batch of 2B rows (every op is
    row-wise, so the terms are those of separate passes, up to float rounding).
    """

    def __init__(self, model: CFModel, cfg: LossConfig) -> None:
        super().__init__()
        self.cfg = cfg
        width = model.objects * model.cfg.hidden
        self.head = torch.nn.Sequential(
            torch.nn.Linear(width, width), torch.nn.ReLU(), torch.nn.Linear(width, width)
        )
        mask = model.moving.float() if cfg.dims == "moving" else torch.ones_like(model.predict)
        self.register_buffer("mask", mask)

    def forward(
        self, model: CFModel, ab: torch.Tensor, c: torch.Tensor, d: torch.Tensor
    ) -> tuple[torch.Tensor, dict[str, float]]:
        steps = ab.shape[1] - 1
        n = len(ab)
        contrastive = self.cfg.contrastive > 0 and n > 1
        if contrastive:  # U(AB) and U(CD) in one pass over a batch of 2B windows
            u, u_cd = model.encode(torch.cat([ab, torch.cat([c[:, None], d], dim=1)])).split(n)
        else:
            u = model.encode(ab)
        if self.cfg.reconstruct_b > 0:  # the rollouts from C and from A in one of 2B rows
            both = model.rollout_z(torch.cat([c, ab[:, 0]]), torch.cat([u, u]), steps)
            pred_d, pred_b = both.split(n)
        else:
            pred_d = model.rollout_z(c, u, steps)
        terms = {"d": masked_mse(pred_d, model.normalise(d), self.mask)}
        total = terms["d"]
        if self.cfg.reconstruct_b > 0:
            terms["b"] = masked_mse(pred_b, model.normalise(ab[:, 1:]), self.mask)
            total = total + self.cfg.reconstruct_b * terms["b"]
        if contrastive:
            terms["nce"] = info_nce(
                self.head(u.flatten(1)), self.head(u_cd.flatten(1)), self.cfg.temperature
            )
            total = total + self.cfg.contrastive * terms["nce"]
        return total, {k: float(v.detach()) for k, v in terms.items()}
