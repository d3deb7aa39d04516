"""``cftrain``: SAC agents reading the causal representation, and their evaluation."""

from __future__ import annotations

import json
from typing import Annotated

import typer

from cfdata.tasks import SKIP_FRAME, TASKS

app = typer.Typer(add_completion=False, no_args_is_help=True, help=__doc__)


@app.callback()
def _root() -> None:
    """Agent training commands."""


@app.command()
def tasks(as_json: Annotated[bool, typer.Option("--json", help="print JSON")] = False) -> None:
    """The supported tasks with the paper's dense reward weights and frame skip."""
    rows = {
        name: {"dense_reward_weights": list(t.dense_reward_weights), "skip_frame": SKIP_FRAME}
        for name, t in TASKS.items()
    }
    if as_json:
        typer.echo(json.dumps(rows))
        return
    for name, row in rows.items():
        typer.echo(
            f"{name}: dense reward weights {row['dense_reward_weights']}, "
            f"skip_frame {row['skip_frame']}"
        )


def main() -> None:
    app()
