"""Batched inference: U for every triplet, and D predicted with U as inferred, zeroed or
shuffled."""

from __future__ import annotations

from collections.abc import Callable

import numpy as np
import torch

from cfmodels.model import CFModel

BATCH = 512


def _batches(n: int):
    for i in range(0, n, BATCH):
        yield slice(i, min(i + BATCH, n))


@torch.no_grad()
def infer_u(
    model: CFModel, ab: np.ndarray, progress: Callable[[int], None] | None = None
) -> np.ndarray:
    """AB windows (N, T, D) -> U (N, K, H) float32; ``progress(n)`` after each batch of n."""
    model.eval()
    dev = model.mean.device
    out = []
    for s in _batches(len(ab)):
        out.append(model.encode(torch.as_tensor(ab[s], device=dev)).cpu().numpy())
        if progress is not None:
            progress(s.stop - s.start)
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
