"""Probes of what a representation holds about the confounders (evaluation only).

The confounder values reach these functions and nothing else: the CF model never sees them.
"""

from __future__ import annotations

import numpy as np
import torch
from torch import nn

RIDGE_ALPHAS = (1e-4, 1e-3, 1e-2, 1e-1, 1.0, 10.0, 100.0)
FOLDS = 5


def r2(pred: np.ndarray, y: np.ndarray) -> float:
    """Coefficient of determination of ``pred`` against ``y`` (N,)."""
    ss = float(np.square(y - y.mean()).sum())
    return 1.0 - float(np.square(y - pred).sum()) / ss if ss > 0 else float("nan")


def _standardise(train: np.ndarray, test: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    mean = train.mean(axis=0)
    std = train.std(axis=0)
    std = np.where(std > 1e-12, std, 1.0)
    return (train - mean) / std, (test - mean) / std


def _ridge_fit(x: np.ndarray, y: np.ndarray, alpha: float) -> tuple[np.ndarray, float]:
    xm = x.mean(axis=0)
    ym = y.mean()
    xc = x - xm
    w = np.linalg.solve(xc.T @ xc + alpha * len(x) * np.eye(x.shape[1]), xc.T @ (y - ym))
    return w, float(ym - xm @ w)


def ridge_predict(x_train: np.ndarray, y_train: np.ndarray, x_test: np.ndarray) -> np.ndarray:
    """Ridge regression on standardised features, alpha by 5-fold CV on the training rows;
    predictions for the test rows. x (N, F), y (N,)."""
    x_train, x_test = _standardise(x_train.astype(np.float64), x_test.astype(np.float64))
    folds = np.arange(len(x_train)) % FOLDS

    def cv(alpha: float) -> float:
        err = 0.0
        for k in range(FOLDS):
            w, b = _ridge_fit(x_train[folds != k], y_train[folds != k], alpha)
            err += float(np.square(x_train[folds == k] @ w + b - y_train[folds == k]).sum())
        return err

    alpha = min(RIDGE_ALPHAS, key=cv) if len(x_train) >= 2 * FOLDS else 1.0
    w, b = _ridge_fit(x_train, y_train, alpha)
    return x_test @ w + b


def ridge_r2(
    x_train: np.ndarray, y_train: np.ndarray, x_test: np.ndarray, y_test: np.ndarray
) -> float:
    """R^2 on the test rows of :func:`ridge_predict`."""
    return r2(ridge_predict(x_train, y_train, x_test), y_test)


def probe(
    x_train: np.ndarray, labels_train: dict, x_test: np.ndarray, labels_test: dict
) -> dict[str, float]:
    """Ridge R^2 per confounder from features x (N, F)."""
    return {k: ridge_r2(x_train, labels_train[k], x_test, labels_test[k]) for k in labels_train}


def ab_statistics(ab: np.ndarray) -> np.ndarray:
    """Simple features of AB (N, T, D): per-dim mean, std and last-minus-first -> (N, 3D)."""
    return np.concatenate([ab.mean(axis=1), ab.std(axis=1), ab[:, -1] - ab[:, 0]], axis=1)


class _Regressor(nn.Module):
    """A CF model's encoder (AB (N, T, D) -> U (N, K, H)) and a linear head to the labels."""

    def __init__(self, model: nn.Module, width: int, out: int) -> None:
        super().__init__()
        self.model = model
        self.out = nn.Linear(width, out)

    def forward(self, x: torch.Tensor) -> torch.Tensor:
        return self.out(self.model.encode(x).flatten(1))


def supervised_baseline(
    model: nn.Module,
    width: int,
    ab_train: np.ndarray,
    labels_train: dict,
    ab_test: np.ndarray,
    labels_test: dict,
    seed: int,
    epochs: int = 60,
) -> dict[str, float]:
    """R^2 of the encoder of ``model`` (an untrained CF model whose U has ``width`` values) and a
    linear head, trained on AB for the labels themselves: what this architecture can extract.

    The last 10% of the training rows pick the epoch (early stopping)."""
    names = list(labels_train)
    if not names:
        return {}
    torch.manual_seed(seed)
    y = np.stack([labels_train[k] for k in names], axis=1)
    ym = y.mean(axis=0)
    ys = np.where(y.std(axis=0) > 0, y.std(axis=0), 1.0)
    x = torch.as_tensor(ab_train, dtype=torch.float32)
    yt = torch.as_tensor((y - ym) / ys, dtype=torch.float32)
    n_fit = max(1, int(0.9 * len(x)))
    model = _Regressor(model, width, len(names))
    opt = torch.optim.Adam(model.parameters(), lr=1e-3)
    gen = torch.Generator().manual_seed(seed)
    best = float("inf")
    best_state = None
    for _ in range(epochs):
        model.train()
        for idx in torch.randperm(n_fit, generator=gen).split(64):
            opt.zero_grad()
            nn.functional.mse_loss(model(x[idx]), yt[idx]).backward()
            opt.step()
        model.eval()
        with torch.no_grad():
            hold = x[n_fit:] if n_fit < len(x) else x
            target = yt[n_fit:] if n_fit < len(x) else yt
            loss = float(nn.functional.mse_loss(model(hold), target))
        if loss < best:
            best = loss
            best_state = {k: v.clone() for k, v in model.state_dict().items()}
    model.load_state_dict(best_state)
    with torch.no_grad():
        pred = model(torch.as_tensor(ab_test, dtype=torch.float32)).numpy() * ys + ym
    return {k: r2(pred[:, i], labels_test[k]) for i, k in enumerate(names)}
