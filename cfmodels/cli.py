"""``cfmodels``: fit the counterfactual model, evaluate it, export the causal representation."""

# Each command imports the code that does its work when it runs, so that the command line
# (``--help``, completion, a usage error) starts without it.

from __future__ import annotations

import json
from dataclasses import replace
from pathlib import Path
from typing import Annotated

import typer

import cfmodels.install  # noqa: F401  (its needs in the install hints)
from cfdata import shell
from cfdata.data.tasks import TASK_NAMES
from cfmodels.config import PRESETS, FitConfig
from cfmodels.viz_config import VizConfig

app = typer.Typer(no_args_is_help=True, help=__doc__)
MODEL = (*shell.READ, "torch", "pyarrow", "matplotlib")

Files = Annotated[list[str], typer.Argument(help="recordings: files, folders or globs")]
Model = Annotated[Path, typer.Option(help="model folder made by `cfmodels fit`")]
Incomplete = Annotated[
    bool, typer.Option(help="read recordings whose writer did not finish (says what is missing)")
]
CacheDir = Annotated[
    Path | None, typer.Option(help="triplet cache (default $CFMODELS_CACHE or ~/.cache/causalcf)")
]


@app.callback()
def _root(version: Annotated[bool, shell.version_option("cfmodels")] = False) -> None:
    """Counterfactual model commands."""


@app.command()
@shell.needs(*MODEL)
@shell.config_command(FitConfig, presets=PRESETS)
def fit(
    files: Files,
    config: FitConfig,
    out: Annotated[Path, typer.Option(help="model folder")] = Path("runs/cf/default"),
    resume: Annotated[bool, typer.Option(help="continue the fit in --out")] = False,
    force: Annotated[bool, typer.Option(help="start over in a folder that holds a fit")] = False,
    init: Annotated[
        Path | None, typer.Option(help="start from this model folder's weights (same preset)")
    ] = None,
    cache_dir: CacheDir = None,
    allow_incomplete: Incomplete = False,
    tensorboard: Annotated[
        bool, typer.Option(help="also write each epoch's losses for TensorBoard to OUT/tensorboard")
    ] = False,
) -> None:
    """Fit the CF model on recorded triplets; writes model, metrics, curves, causal_rep.npy."""
    from cfmodels.fitting import fit as run
    from cfmodels.report import fit_progress, summary_lines

    if tensorboard:
        shell.require("tensorboard")
    hint = f"finished epochs are kept; continue with --resume --out {out}"
    opts = dict(resume=resume, force=force, init=init, cache_dir=cache_dir, tensorboard=tensorboard)
    opts["allow_incomplete"] = allow_incomplete
    with shell.guard(hint), fit_progress() as (progress, on_start):
        result = run(files, config.validate(), out, progress=progress, on_start=on_start, **opts)
    typer.echo("\n".join([*summary_lines(result.metrics), str(result.out)]))


@app.command("eval")
@shell.needs(*MODEL)
def evaluate(
    files: Files,
    model: Model,
    as_json: Annotated[bool, typer.Option("--json", help="print the metrics as JSON")] = False,
    seed: Annotated[int, typer.Option(help="seed of the U shuffle")] = 0,
    cache_dir: CacheDir = None,
    allow_incomplete: Incomplete = False,
) -> None:
    """Metrics of a fitted model on other recordings (all their triplets)."""
    from cfdata.base import jsonfile
    from cfmodels.evaluate import evaluate_files
    from cfmodels.report import summary_lines

    with shell.guard():
        metrics = evaluate_files(files, model, seed, cache_dir, allow_incomplete)
    lines = [f"{metrics['triplets']} triplets from {metrics['files']} file(s)"]
    typer.echo(
        jsonfile.dumps(metrics, indent=2) if as_json else "\n".join(lines + summary_lines(metrics))
    )


@app.command()
@shell.needs(*MODEL)
def rep(
    files: Files,
    model: Model,
    out: Annotated[
        Path, typer.Option(help="output: .npy (N, K*H) float32, or .parquet with triplet ids")
    ] = Path("reps.npy"),
    force: Annotated[bool, typer.Option(help="overwrite --out")] = False,
    cache_dir: CacheDir = None,
    allow_incomplete: Incomplete = False,
) -> None:
    """U for every triplet of FILES (files in the order given, triplets in recording order)."""
    from cfmodels.rep import export_representations

    with shell.guard(), shell.counter("encoding", None) as advance:
        u = export_representations(
            files,
            model,
            out,
            force=force,
            cache_dir=cache_dir,
            allow_incomplete=allow_incomplete,
            on_start=advance.start,
            progress=advance,
        )
    typer.echo(f"{out}: {u.shape[0]} representations of {u.shape[1]} values")


@app.command()
@shell.needs(*MODEL, "rerun")
@shell.config_command(VizConfig)
def viz(
    file: Annotated[Path, typer.Argument(help="a recording with triplets")], config: VizConfig
) -> None:
    """Write a Rerun recording of the model's counterfactual predictions against the truth."""
    from cfdata.viz.rrd import open_viewer
    from cfdata.viz.serve import check_ports, serve
    from cfmodels.viz import viz as run

    with shell.guard():
        if config.serve:  # before the work: a port in use is said at once
            check_ports(config.bind, config.port, config.grpc_port)
        r = run(replace(config, file=file, out=config.out or Path("viz.rrd")))
        typer.echo(
            f"{r.out}: {r.triplets} triplets, mean per-step MSE {r.mean_error_z:.4g} ({r.units})"
            + (f"; figure {r.png}" if r.png else "")
            + f"\nopen it with: rerun {r.out}"
        )
        if config.spawn:
            open_viewer(r.out)
        if config.serve:
            serve(r.out, config.bind, config.port, config.grpc_port)


@app.command()
def layout(
    task: Annotated[str, typer.Option(help=f"the task ({', '.join(TASK_NAMES)})")] = "pushing",
    as_json: Annotated[bool, typer.Option("--json", help="print JSON")] = False,
) -> None:
    """A task's observation layout the CF model's tokenizer reads (variables, index ranges and
    the object token each belongs to)."""
    from cfdata.data.tasks import task_spec

    with shell.guard():
        lay = task_spec(task).layout
    if as_json:
        typer.echo(json.dumps(lay.to_json()))
        return
    owners = {f"{b.prefix}.{f.name}": b.owner for b in lay.blocks for f in b.fields}
    for var in lay.variables:
        s = lay.slice(var)
        owner = "every token" if owners[var] is None else f"token {owners[var]}"
        typer.echo(f"{s.start:3d}-{s.stop - 1:3d}  {var}  ({owner})")


def main() -> None:
    shell.run_app(app)
