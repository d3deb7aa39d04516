"""``cfdata``: record, inspect, validate and recover counterfactual CausalWorld recordings."""

from __future__ import annotations

import json
import sys
from pathlib import Path
from typing import Annotated

import typer
from rich.console import Console
from rich.table import Table

from cfdata._cli import Limit, PickSeed, Spawn, Triplets, console, fail, progress_bar
from cfdata.config import DEFAULT_CONFOUNDERS, Factual, Mode, RecordConfig
from cfdata.errors import CfdataError
from cfdata.interventions import Space, Target, parse_targets

app = typer.Typer(add_completion=False, no_args_is_help=True, help=__doc__)


def _confounders(mode: Mode, names: str) -> tuple[Target, ...]:
    if names == "default":
        return DEFAULT_CONFOUNDERS if mode is Mode.COUNTERFACTUAL else ()
    return tuple(parse_targets(names)) if names != "none" else ()


def _intervene(mode: Mode, name: str) -> Target | None:
    if name == "default":
        return None if mode is Mode.PLAIN else Target.GOAL_POSE
    return None if name == "none" else parse_targets(name)[0]


@app.command()
def record(
    task: Annotated[str, typer.Option(help="pushing or picking")] = "pushing",
    mode: Annotated[
        Mode, typer.Option(help="counterfactual, paper or plain")
    ] = Mode.COUNTERFACTUAL,
    count: Annotated[int, typer.Option(help="triplets, or episodes in plain mode")] = 10,
    horizon: Annotated[int, typer.Option(help="T: observations in AB; D has T-1")] = 30,
    actor: Annotated[str, typer.Option(help="pretrained, random or an SB3 .zip")] = "pretrained",
    confounders: Annotated[
        str, typer.Option(help="comma-separated targets latched per triplet; 'default' or 'none'")
    ] = "default",
    intervene: Annotated[
        str, typer.Option(help="do-intervention (goal_pose, block_pose, ...); 'default' or 'none'")
    ] = "default",
    space: Annotated[Space, typer.Option(help="space of the confounders: A, B or AB")] = Space.A,
    intervene_space: Annotated[Space, typer.Option(help="space of do-interventions")] = Space.A,
    factual: Annotated[Factual, typer.Option(help="start of A")] = Factual.SAMPLED,
    episode_steps: Annotated[int, typer.Option(help="plain mode: steps per episode")] = 834,
    seed: Annotated[int, typer.Option(help="run seed")] = 0,
    workers: Annotated[int, typer.Option(help="processes, one shard file each")] = 1,
    out: Annotated[Path, typer.Option(help="output .mcap")] = Path(
        "recordings/counterfactual.mcap"
    ),
    force: Annotated[bool, typer.Option(help="overwrite existing files")] = False,
) -> None:
    """Record CausalWorld rollouts and interventions into MCAP."""
    from cfdata.record import record as run

    try:
        cfg = RecordConfig(
            task=task,
            mode=mode,
            count=count,
            horizon=horizon,
            actor=actor,
            confounders=_confounders(mode, confounders),
            intervene=_intervene(mode, intervene),
            space=space,
            intervene_space=intervene_space,
            factual=factual,
            seed=seed,
            workers=workers,
            out=out,
            episode_steps=episode_steps,
        ).validate()
        with progress_bar() as bar:
            job = bar.add_task(f"recording {mode.value}", total=count)
            paths = run(cfg, progress=lambda n: bar.advance(job, n), force=force)
    except CfdataError as exc:
        raise fail(exc) from None
    except KeyboardInterrupt:
        console.print("interrupted: finished episodes are kept in the .partial file(s)")
        raise typer.Exit(code=130) from None
    for p in paths:
        typer.echo(str(p))


def _open(path: Path):
    from cfdata.reader import open_recording

    return open_recording(path)


@app.command()
def info(
    files: Annotated[list[Path], typer.Argument(help="recordings")],
    as_json: Annotated[bool, typer.Option("--json", help="print JSON")] = False,
) -> None:
    """Counts of episodes, triplets, steps and interventions; task, mode, completeness."""
    try:
        summaries = [_open(f).summary() for f in files]
    except CfdataError as exc:
        raise fail(exc) from None
    if as_json:
        typer.echo(json.dumps(summaries[0] if len(summaries) == 1 else summaries, indent=2))
        return
    table = Table(
        "file",
        "task",
        "mode",
        "schema",
        "episodes",
        "triplets",
        "steps",
        "interventions",
        "complete",
    )
    for s in summaries:
        ivs = ", ".join(f"{k} {v}" for k, v in s["interventions"].items())
        table.add_row(
            Path(s["path"]).name,
            s["task"],
            s["mode"],
            str(s["schema_version"]),
            str(s["episodes"]),
            str(s["triplets"]),
            str(s["steps"]),
            ivs,
            "yes" if s["complete"] else "[red]no[/red]",
        )
    out = Console()
    if not out.is_terminal:
        out = Console(width=160)
    out.print(table)


@app.command()
def validate(
    files: Annotated[list[Path], typer.Argument(help="recordings")],
    resimulate: Annotated[int, typer.Option(help="replay N episodes per file")] = 0,
) -> None:
    """Check integrity and invariants; --resimulate N replays episodes (deviation 0 expected)."""
    from cfdata.validate import validate as check

    failed = False
    try:
        for f in files:
            r = check(_open(f), resimulate=resimulate)
            counts = ", ".join(f"{v} {k}" for k, v in r.checked.items())
            line = f"{f}: {'ok' if r.ok else 'FAILED'} ({counts}"
            if r.resimulated:
                line += f"; {r.resimulated} re-simulated, max deviation {r.max_deviation:.3g}"
            typer.echo(line + ")")
            for p in r.problems:
                typer.echo(f"  - {p}")
            failed |= not r.ok
    except CfdataError as exc:
        raise fail(exc) from None
    if failed:
        raise typer.Exit(code=1)


@app.command()
def recover(
    file: Annotated[Path, typer.Argument(help="a .partial (or damaged) recording")],
    out: Annotated[
        Path | None, typer.Option(help="output (default: the name without .partial)")
    ] = None,
    force: Annotated[bool, typer.Option(help="overwrite the output")] = False,
) -> None:
    """Rewrite a partial recording as a clean indexed file (and re-read it)."""
    from cfdata.recover import recover as run

    try:
        rec = run(file, out, force=force)
    except CfdataError as exc:
        raise fail(exc) from None
    s = rec.summary()
    typer.echo(f"{rec.path}: {s['episodes']} episodes, {s['triplets']} triplets recovered")


@app.command()
def view(
    file: Annotated[Path, typer.Argument(help="a recording")],
    out: Annotated[Path | None, typer.Option(help="output .rrd (default: FILE with .rrd)")] = None,
    triplets: Triplets = None,
    limit: Limit = 20,
    seed: PickSeed = None,
    spawn: Spawn = False,
    force: Annotated[bool, typer.Option(help="overwrite --out")] = False,
) -> None:
    """Write a Rerun recording of FILE: factual and counterfactual windows side by side."""
    from cfdata.viz.rrd import open_viewer, parse_indices
    from cfdata.viz.view import view as run

    out = out or file.with_suffix(".rrd")
    try:
        r = run(file, out, parse_indices(triplets), limit, force, seed)
        typer.echo(f"{r.out}: {r.windows} windows, {r.steps} steps; open it with: rerun {r.out}")
        if spawn:
            open_viewer(r.out)
    except CfdataError as exc:
        raise fail(exc) from None


def main() -> None:
    try:
        app()
    except BrokenPipeError:
        sys.exit(0)
