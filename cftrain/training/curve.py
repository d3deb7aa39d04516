"""The training curve of a run: mean fractional success over 100 episodes against steps."""

from __future__ import annotations

import csv
from pathlib import Path

import numpy as np

WINDOW = 100


def read_monitor(path: Path) -> tuple[np.ndarray, np.ndarray]:
    """(steps at the end of each episode, last fractional success of each episode)."""
    if not path.is_file():
        return np.zeros(0), np.zeros(0)
    with open(path) as f:
        next(f)  # the JSON header line
        rows = list(csv.DictReader(f))
    lengths = np.array([int(float(r["l"])) for r in rows])
    success = np.array([float(r["fractional_success"]) for r in rows])
    return np.cumsum(lengths), success


def plot_curve(monitor: Path, out: Path, title: str = "") -> None:
    # matplotlib, PIL: imported where used, not at start-up
    import matplotlib

    matplotlib.use("Agg")
    # matplotlib, PIL: imported where used, not at start-up
    import matplotlib.pyplot as plt

    steps, success = read_monitor(monitor)
    fig, ax = plt.subplots(figsize=(6, 3.5))
    if len(success):
        kernel = np.ones(min(WINDOW, len(success)))
        mean = np.convolve(success, kernel, "full")[: len(success)]
        mean /= np.convolve(np.ones(len(success)), kernel, "full")[: len(success)]
        ax.plot(steps, mean)
    ax.set_xlabel("environment steps")
    ax.set_ylabel(f"fractional success (mean of {WINDOW} episodes)")
    ax.set_ylim(0, 1)
    ax.set_title(title)
    fig.tight_layout()
    fig.savefig(out, dpi=100)
    plt.close(fig)
