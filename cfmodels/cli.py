"""``cfmodels``: the counterfactual model and its causal representation."""

from __future__ import annotations

import json
from typing import Annotated

import typer

from cfdata.layout import LAYOUT

app = typer.Typer(add_completion=False, no_args_is_help=True, help=__doc__)


@app.callback()
def _root() -> None:
    """Counterfactual model commands."""


@app.command()
def layout(as_json: Annotated[bool, typer.Option("--json", help="print JSON")] = False) -> None:
    """The observation layout the CF model's tokenizer reads (variables and index ranges)."""
    if as_json:
        typer.echo(json.dumps(LAYOUT.to_json()))
        return
    for var in LAYOUT.variables:
        s = LAYOUT.slice(var)
        typer.echo(f"{s.start:3d}-{s.stop - 1:3d}  {var}")


def main() -> None:
    app()
