"""``cftrain report``: evaluation scores of several runs, grouped by variant, mean +- std over
seeds, as Markdown, JSON and one comparison chart."""

from __future__ import annotations

import json
from collections import defaultdict
from pathlib import Path

import numpy as np

from cfdata.base.atomic import write_text
from cfdata.base.errors import ConfigError
from cfdata.base.outputs import check_folder
from cftrain.common.manipulation import INERT


def find_scores(path: Path) -> Path:
    """A scores.json, or the newest one under a run folder's ``eval/``."""
    if path.is_file():
        return path
    found = sorted(path.glob("eval/*/scores.json")) if path.is_dir() else []
    if not found:
        raise ConfigError(f"{path}: no scores.json (run `cftrain eval` first)")
    return found[-1]


def load_scores(paths: list[Path]) -> list[dict]:
    out = []
    for p in map(find_scores, paths):
        try:
            scores = json.loads(p.read_text())
        except (json.JSONDecodeError, OSError, UnicodeDecodeError) as exc:
            raise ConfigError(f"{p}: unreadable scores ({type(exc).__name__})") from None
        if not _is_scores(scores):
            raise ConfigError(f"{p}: not a `cftrain eval` scores.json (label and protocols)")
        out.append(scores)
    return out


def _is_scores(obj) -> bool:
    """The shape :func:`aggregate` reads: a label and protocol -> metric -> mean."""
    return (
        isinstance(obj, dict)
        and isinstance(obj.get("label"), str)
        and isinstance(obj.get("protocols"), dict)
        and all(
            isinstance(s, dict)
            and all(
                isinstance(v, dict) and isinstance(v.get("mean"), int | float)
                for k, v in s.items()
                if k in ("full_integrated", "last", "last_integrated")
            )
            for s in obj["protocols"].values()
        )
    )


def aggregate(runs: list[dict], metric: str = "full_integrated") -> dict:
    """label -> protocol -> {"mean", "std", "seeds"} of the per-run means of ``metric``, and
    ``changed_fraction``, the median over runs of the agents' changed fractions
    (:mod:`cftrain.common.manipulation`), where the scores hold them."""
    if metric not in ("full_integrated", "last", "last_integrated"):
        raise ConfigError(f"unknown metric {metric!r}; use full_integrated, last, last_integrated")
    values: dict[str, dict[str, list[float]]] = defaultdict(lambda: defaultdict(list))
    changed: dict[str, dict[str, list[float]]] = defaultdict(lambda: defaultdict(list))
    for run in runs:
        for protocol, scores in run["protocols"].items():
            values[run["label"]][protocol].append(scores[metric]["mean"])
            if isinstance(scores.get("changed_fraction"), int | float):
                changed[run["label"]][protocol].append(scores["changed_fraction"])
    out: dict = {}
    for label, protocols in values.items():
        out[label] = {}
        for p, v in sorted(protocols.items(), key=lambda kv: int(kv[0][1:])):
            cell = {"mean": float(np.mean(v)), "std": float(np.std(v)), "seeds": len(v)}
            if changed[label][p]:
                cell["changed_fraction"] = float(np.median(changed[label][p]))
            out[label][p] = cell
    return out


def _changed(row: dict) -> str:
    """A row's changed fraction: the median over its protocols, "inert" below 0.25."""
    found = [c["changed_fraction"] for c in row.values() if "changed_fraction" in c]
    if not found:
        return "-"
    median = float(np.median(found))
    return f"{median:.2f}" + (" (inert)" if median < INERT else "")


def _protocols(table: dict) -> list[str]:
    return sorted({p for row in table.values() for p in row}, key=lambda p: int(p[1:]))


def markdown(table: dict) -> str:
    protocols = _protocols(table)
    lines = [
        "| run | seeds | changed | " + " | ".join(protocols) + " |",
        "|---|---|---|" + "---|" * len(protocols),
    ]
    for label, row in table.items():
        seeds = max(c["seeds"] for c in row.values())
        cells = [
            f"{row[p]['mean']:.2f} +- {row[p]['std']:.2f}" if p in row else "" for p in protocols
        ]
        lines.append(f"| {label} | {seeds} | {_changed(row)} | " + " | ".join(cells) + " |")
    return "\n".join(lines) + "\n"


def write_report(table: dict, out: Path) -> None:
    """``report.json``, ``report.md`` and ``report.png`` in the folder ``out`` (made if needed;
    a file there, or a folder that cannot be written, is one OutputError)."""
    check_folder(out)
    write_text(out / "report.json", json.dumps(table, indent=2))  # each whole or not at all
    write_text(out / "report.md", markdown(table))
    # matplotlib, PIL: imported where used, not at start-up
    import matplotlib

    matplotlib.use("Agg")
    # matplotlib, PIL: imported where used, not at start-up
    import matplotlib.pyplot as plt

    protocols = _protocols(table)
    width = 0.8 / max(len(table), 1)
    fig, ax = plt.subplots(figsize=(max(6, 0.7 * len(protocols) + 2), 3.5))
    for i, (label, row) in enumerate(table.items()):
        x = np.arange(len(protocols)) + i * width
        means = [row.get(p, {}).get("mean", np.nan) for p in protocols]
        stds = [row.get(p, {}).get("std", 0.0) for p in protocols]
        ax.bar(x, means, width, yerr=stds, label=label, capsize=2)
    ax.set_xticks(np.arange(len(protocols)) + width * (len(table) - 1) / 2, protocols)
    ax.set_ylim(0, 1)
    ax.set_ylabel("full-integrated fractional success")
    ax.legend(fontsize=8)
    fig.tight_layout()
    fig.savefig(out / "report.png", dpi=100)
    plt.close(fig)
