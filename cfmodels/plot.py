"""Figures for reports: the training curves of a fit, predicted against true trajectories."""

from __future__ import annotations

from pathlib import Path

import numpy as np

from cfdata.data.layout import LAYOUT, ObservationLayout
from cfdata.data.shapes import shapes, tracked


def plot_history(history: list[dict], path: Path) -> None:
    """One panel per objective term, training and validation per epoch, log scale."""
    # matplotlib, PIL: imported where used, not at start-up
    import matplotlib

    matplotlib.use("Agg")
    # matplotlib, PIL: imported where used, not at start-up
    import matplotlib.pyplot as plt

    terms = list(history[0]["train"]) if history else ["loss"]
    fig, axes = plt.subplots(1, len(terms), figsize=(4 * len(terms), 3.2), squeeze=False)
    epochs = [h["epoch"] for h in history]
    for ax, term in zip(axes[0], terms, strict=True):
        for split in ("train", "val"):
            ys = [h[split].get(term, float("nan")) for h in history]
            ax.plot(epochs, ys, label=split, marker="." if len(epochs) < 30 else None)
        ax.set_title(term)
        ax.set_xlabel("epoch")
        if all(y > 0 for h in history for y in (h["train"].get(term, 1), h["val"].get(term, 1))):
            ax.set_yscale("log")
        ax.legend()
    fig.tight_layout()
    fig.savefig(path, dpi=100)
    plt.close(fig)


def plot_trajectories(
    truth: np.ndarray,
    prediction: np.ndarray,
    factual: np.ndarray,
    indices: list[int],
    path: Path,
    layout: ObservationLayout = LAYOUT,
    panels: int = 6,
) -> None:
    """Top view of each object's path per triplet (each fingertip's in reaching): AB (grey),
    true C->D (green), predicted (orange), and the goals. Inputs (N, T, D) in physical units;
    the first ``panels`` triplets."""
    # matplotlib, PIL: imported where used, not at start-up
    import matplotlib

    matplotlib.use("Agg")
    # matplotlib, PIL: imported where used, not at start-up
    import matplotlib.pyplot as plt

    paths = [s for _, s in tracked(layout)]
    goals = [s.position for s in shapes(layout) if s.kind == "goal"]
    n = min(len(truth), panels)
    cols = min(n, 3)
    rows = -(-n // cols)
    fig, axes = plt.subplots(rows, cols, figsize=(3.6 * cols, 3.4 * rows), squeeze=False)
    for k, ax in enumerate(axes.flat):
        if k >= n:
            ax.axis("off")
            continue
        for arr, colour, label, style in (
            (factual[k], "0.6", "AB (factual)", "--"),
            (truth[k], "tab:green", "D (true)", "-"),
            (prediction[k], "tab:orange", "D (predicted)", "-"),
        ):
            for i, pos in enumerate(paths):
                xy = arr[:, pos] * 100
                ax.plot(xy[:, 0], xy[:, 1], style, color=colour, label=None if i else label)
                ax.plot(xy[-1, 0], xy[-1, 1], "o", color=colour, ms=4)
        for i, goal in enumerate(goals):
            g = truth[k, 0, goal] * 100
            ax.plot(g[0], g[1], "x", color="tab:green", ms=8, label=None if i else "goal (C)")
        ax.set_title(f"triplet {indices[k]}", fontsize=9)
        ax.set_xlabel("x (cm)")
        ax.set_ylabel("y (cm)")
        ax.set_aspect("equal", adjustable="datalim")
    axes.flat[0].legend(fontsize=7, loc="best")
    fig.tight_layout()
    fig.savefig(path, dpi=100)
    plt.close(fig)
