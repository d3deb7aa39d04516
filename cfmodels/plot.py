"""Figures for reports: the training curves of a fit, predicted against true trajectories."""

from __future__ import annotations

from pathlib import Path

import numpy as np

from cfdata.data.layout import LAYOUT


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
    panels: int = 6,
) -> None:
    """Top view of the block's path per triplet: AB (grey), true C->D (green), predicted
    (orange), and the goal. Inputs (N, T, D) in physical units; the first ``panels`` triplets."""
    # matplotlib, PIL: imported where used, not at start-up
    import matplotlib

    matplotlib.use("Agg")
    # matplotlib, PIL: imported where used, not at start-up
    import matplotlib.pyplot as plt

    pos = LAYOUT.slice("tool_block.cartesian_position")
    goal = LAYOUT.slice("goal_block.cartesian_position")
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
            xy = arr[:, pos] * 100
            ax.plot(xy[:, 0], xy[:, 1], style, color=colour, label=label)
            ax.plot(xy[-1, 0], xy[-1, 1], "o", color=colour, ms=4)
        g = truth[k, 0, goal] * 100
        ax.plot(g[0], g[1], "x", color="tab:green", ms=8, label="goal (C)")
        ax.set_title(f"triplet {indices[k]}", fontsize=9)
        ax.set_xlabel("x (cm)")
        ax.set_ylabel("y (cm)")
        ax.set_aspect("equal", adjustable="datalim")
    axes.flat[0].legend(fontsize=7, loc="best")
    fig.tight_layout()
    fig.savefig(path, dpi=100)
    plt.close(fig)
