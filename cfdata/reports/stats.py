"""Per-field statistics of a dataset, as LeRobot's ``stats.json`` holds them: for every
observation value and every action value, mean, std, min, max and quantiles over the rows, with
the counts behind them (``cfdata export`` writes ``stats.json``; ``cfdata info --stats`` prints
them).

Observations are counted per observation (an episode of N transitions has N + 1), actions per
transition; both as the recording stores them (observations as the agent saw them).

Example:
    >>> from cfdata.reports.stats import field_stats
    >>> import numpy as np
    >>> s = field_stats(np.array([[0.0, 1.0], [2.0, 3.0]]))
    >>> s["mean"], s["min"], s["count"]
    ([1.0, 2.0], [0.0, 1.0], [2])
"""

from __future__ import annotations

import numpy as np

from cfdata.base.errors import ConfigError
from cfdata.data.layout import JOINT_NAMES, LAYOUT

#: The quantiles given, as LeRobot names them (q01 ... q99).
QUANTILES = (0.01, 0.10, 0.50, 0.90, 0.99)


def field_stats(values: np.ndarray) -> dict:
    """Statistics of ``values`` (N, K) per column: lists of K floats, and ``count`` [N]."""
    x = np.asarray(values, np.float64)
    if not len(x):
        return {"count": [0]}
    q = np.quantile(x, QUANTILES, axis=0)
    out = {
        "mean": x.mean(axis=0).tolist(),
        "std": x.std(axis=0).tolist(),
        "min": x.min(axis=0).tolist(),
        "max": x.max(axis=0).tolist(),
        **{f"q{round(p * 100):02d}": row.tolist() for p, row in zip(QUANTILES, q, strict=True)},
        "count": [len(x)],
    }
    return out


def dataset_stats(recordings) -> dict:
    """``observation`` and ``action`` statistics over every complete episode of
    ``recordings``, with the names of their values and the episode count."""
    recordings = list(recordings)
    layout = recordings[0].layout if recordings else LAYOUT
    if any(r.layout != layout for r in recordings):
        raise ConfigError("these recordings have different observation layouts (tasks)")
    episodes = [e for r in recordings for e in r.episodes()]
    dim = layout.dim
    obs = np.concatenate([e.observations for e in episodes]) if episodes else np.zeros((0, dim))
    actions = (
        np.concatenate([e.actions for e in episodes])
        if episodes
        else np.zeros((0, len(JOINT_NAMES)))
    )
    return {
        "episodes": len(episodes),
        "observation": {"names": list(layout.names()), **field_stats(obs)},
        "action": {"names": [f"{j} target" for j in JOINT_NAMES], **field_stats(actions)},
    }
