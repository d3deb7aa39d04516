"""Batched inference: U for every triplet, and D predicted with U as inferred, zeroed or
shuffled."""

from __future__ import annotations

import numpy as np
import torch

from cfmodels.model import CFModel

BATCH = 512


def _batches(n: int):
    for i in range(0, n, BATCH):
        yield slice(i, min(i + BATCH, n))


@torch.no_grad()
def infer_u(model: CFModel, ab: np.ndarray) -> np.ndarray:
    """AB windows (N, T, D) -> U (N, K, H) float32."""
    model.eval()
    dev = model.mean.device
    out = [
        model.encode(torch.as_tensor(ab[s], device=dev)).cpu().numpy() for s in _batches(len(ab))
    ]
    return np.concatenate(out) if out else np.zeros((0, model.objects, model.cfg.hidden), "f4")


@torch.no_grad()
def rollout(model: CFModel, c: np.ndarray, u: np.ndarray, steps: int) -> np.ndarray:
    """C (N, D), U (N, K, H) -> predicted D (N, steps, D), raw units."""
    model.eval()
    dev = model.mean.device
    out = [
        model.rollout(torch.as_tensor(c[s], device=dev), torch.as_tensor(u[s], device=dev), steps)
        .cpu()
        .numpy()
        for s in _batches(len(c))
    ]
    return np.concatenate(out)
