"""The training-curve PNG of a fit."""

from __future__ import annotations

from pathlib import Path


def plot_history(history: list[dict], path: Path) -> None:
    """One panel per objective term, training and validation per epoch, log scale."""
    import matplotlib

    matplotlib.use("Agg")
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
