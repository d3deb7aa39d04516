"""``cfdata info``: the summaries of recordings, as dicts or as a table."""

from __future__ import annotations

import json
from pathlib import Path

from cfdata.datasets.sources import expand
from cfdata.format.reader import open_recording
from cfdata.reports.stats import dataset_stats


def summaries(files: list[Path]) -> list[dict]:
    """One :meth:`Recording.summary` per file (a manifest: one per shard)."""

    return [open_recording(f).summary() for f in expand(files)]


def summary_table(rows: list[dict]) -> None:
    """Print ``rows`` as a table on stdout (160 columns when stdout is not a terminal)."""
    # rich: imported where used, not at start-up
    from rich.console import Console
    from rich.table import Table

    columns = ("task", "mode", "schema_version", "episodes", "triplets", "steps")
    table = Table(
        "file", *(c.replace("_version", "") for c in columns), "interventions", "complete"
    )
    for s in rows:
        ivs = ", ".join(f"{k} {v}" for k, v in s["interventions"].items())
        done = "yes" if s["complete"] else "[red]no[/red]"
        table.add_row(Path(s["path"]).name, *(str(s[c]) for c in columns), ivs, done)
    out = Console()
    (out if out.is_terminal else Console(width=160)).print(table)


def print_stats(files: list[Path], as_json: bool) -> None:
    """``cfdata info --stats``: :func:`cfdata.reports.stats.dataset_stats` of ``files`` as JSON or a
    table."""

    result = dataset_stats([open_recording(f) for f in expand(files)])
    if as_json:
        print(json.dumps(result))
    else:
        stats_table(result)


def stats_table(stats: dict) -> None:
    """Print :func:`cfdata.reports.stats.dataset_stats` as one table of every value on stdout."""
    # rich: imported where used, not at start-up
    from rich.console import Console
    from rich.table import Table

    columns = ("mean", "std", "min", "q01", "q50", "q99", "max")
    table = Table("value", *columns, title=f"{stats['episodes']} episodes")
    for kind in ("observation", "action"):
        s = stats[kind]
        table.add_section()
        for i, name in enumerate(s["names"]):
            cells = [f"{s[c][i]:.4g}" for c in columns] if "mean" in s else ["-"] * len(columns)
            table.add_row(f"{kind} {name}", *cells)
    out = Console()
    if not out.is_terminal:
        out = Console(width=160)
    out.print(table)
