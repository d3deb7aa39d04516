"""``cftrain``: SAC agents reading the causal representation, and their evaluation."""

# Each command imports the code that does its work when it runs, so that the command line
# (``--help``, completion, a usage error) starts without it.

from __future__ import annotations

import json
from dataclasses import replace
from enum import StrEnum
from pathlib import Path
from typing import Annotated

import typer

import cfmodels.install  # noqa: F401  (its needs in the install hints; SB3 is in the base table)
from cfdata import shell
from cftrain.common.config import METRICS, EvalConfig, TrainConfig
from cftrain.evaluation.protocols import ConfounderEvalConfig

#: ``cftrain report --metric``: the metrics of scores.json.
Metric = StrEnum("Metric", {m: m for m in METRICS.values()})
app = typer.Typer(no_args_is_help=True, help=__doc__)
AGENT = (*shell.SIMULATE, "torch", "stable_baselines3", "matplotlib")


@app.callback()
def _root(version: Annotated[bool, shell.version_option("cftrain")] = False) -> None:
    """Agent training commands."""


@app.command()
def tasks(as_json: Annotated[bool, typer.Option("--json", help="print JSON")] = False) -> None:
    """The supported tasks: dense reward weights (and where they come from), frame skip,
    observation width, objects and pretrained actor."""
    from cfdata.data.tasks import SKIP_FRAME, TASKS

    rows = {
        name: {
            "dense_reward_weights": list(t.dense_reward_weights),
            "weights_from": t.weights_from,
            "skip_frame": SKIP_FRAME,
            "observation_dim": t.layout.dim,
            "objects": t.layout.objects,
            "pretrained_actor": t.pretrained_actor,
        }
        for name, t in TASKS.items()
    }
    if as_json:
        typer.echo(json.dumps(rows))
        return
    for name, r in rows.items():
        typer.echo(
            f"{name}: dense reward weights {r['dense_reward_weights']} ({r['weights_from']}), "
            f"skip_frame {r['skip_frame']}, {r['observation_dim']} observation values, "
            f"{r['objects']} object token(s), actor {r['pretrained_actor']}"
        )


@app.command()
@shell.needs(*AGENT, "pyarrow")
@shell.config_command(TrainConfig)
def sac(
    config: TrainConfig,
    out: Annotated[Path, typer.Option(help="run folder")] = Path("runs/sac/run"),
    resume: Annotated[bool, typer.Option(help="continue the run in --out")] = False,
    force: Annotated[bool, typer.Option(help="start over in a folder that holds a run")] = False,
) -> None:
    """Train SAC on a variant (the paper's settings by default); checkpoints, resumes."""
    from cftrain.training.progress import train_progress
    from cftrain.training.sac import train

    hint = f"checkpoints are kept; continue with --resume --out {out}"
    if config.tensorboard:
        shell.require("tensorboard")
    with shell.guard(hint):
        config = config.validate()
        with train_progress(config) as progress:
            result = train(config, out, resume=resume, force=force, progress=progress)
    typer.echo(f"{result.run.root}: {result.steps} steps, {result.iterations} CF refits")


@app.command("eval")
@shell.needs(*AGENT)
@shell.config_command(EvalConfig)
def evaluate(
    config: EvalConfig,
    run: Annotated[Path | None, typer.Argument(help="a `cftrain sac` run folder")] = None,
) -> None:
    """Evaluate a run's checkpoint (or the pretrained actor) on the protocols P0-P11."""
    from cftrain.evaluation.output import run_eval

    hint = "finished protocols are kept; continue with --resume"
    with (
        shell.guard(hint),
        shell.counter("episodes", len(config.protocols) * config.episodes) as advance,
    ):
        result = run_eval(replace(config, run=run), progress=advance)
    for name, s in result.scores.items():
        fi = s["full_integrated"]
        typer.echo(f"{name}: full-integrated {fi['mean']:.3f} +- {fi['std']:.3f}")
    typer.echo(str(result.out / "scores.json"))


@app.command("eval-confounders")
@shell.needs(*AGENT)
@shell.config_command(ConfounderEvalConfig)
def eval_confounders(
    config: ConfounderEvalConfig,
    run: Annotated[Path, typer.Argument(help="a `cftrain sac` run folder")],
) -> None:
    """Evaluate a run's checkpoint on protocols that shift only mass and friction (the same
    seeded episodes for every run)."""
    from cftrain.evaluation.confounder_eval import evaluate_run

    config = replace(config, run=run)
    total = config.episodes * len(config.protocols)
    with shell.guard(), shell.counter("episodes", total) as advance:
        path = evaluate_run(config, progress=advance)
    typer.echo(str(path))


@app.command()
@shell.needs(*AGENT)
def sweep(
    config: Annotated[Path, typer.Argument(help="the sweep's TOML (see cftrain/sweeps/config.py)")],
    ray: Annotated[
        str | None,
        typer.Option(
            help="run the trials on Ray Tune: 'local', 'auto' (the running cluster) or HOST:PORT"
        ),
    ] = None,
) -> None:
    """Train, evaluate and report a grid of runs (arms x seeds); a killed sweep resumes where it
    stopped when started again."""
    from cftrain.sweeps.config import load
    from cftrain.sweeps.sweep import sweep as run_sweep

    if ray is not None:
        shell.require("ray")
    hint = "finished trials and checkpoints are kept; run the same command to continue"
    with shell.guard(hint):
        cfg = load(config)
        with shell.counter("trials", None) as advance:
            result = run_sweep(cfg, ray, progress=advance, on_start=advance.start)
    typer.echo(
        f"{result.out}: {len(result.finished)} of {len(cfg.trials)} trials finished "
        f"({len(result.ran)} run now)" + (f"; report in {result.report}" if result.report else "")
    )


@app.command()
@shell.needs("numpy", "matplotlib")
def report(
    runs: Annotated[list[Path], typer.Argument(help="run folders or scores.json files")],
    out: Annotated[Path, typer.Option(help="output folder")] = Path("runs/report"),
    metric: Annotated[
        Metric, typer.Option(help="the fractional-success metric")
    ] = Metric.full_integrated,
    as_json: Annotated[bool, typer.Option("--json", help="print the table as JSON")] = False,
) -> None:
    """Aggregate evaluations by variant across seeds (mean +- std): Markdown, JSON, chart."""
    from cfdata.base.outputs import check_output_folder
    from cftrain.analysis.report import aggregate, load_scores, markdown, write_report

    with shell.guard():
        check_output_folder(out)  # before any input is read
        table = aggregate(load_scores(runs), metric.value)
        write_report(table, out)
    typer.echo(json.dumps(table, indent=2) if as_json else markdown(table))


def main() -> None:
    shell.run_app(app)
