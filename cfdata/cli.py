"""``cfdata``: record, inspect, validate, recover and export counterfactual CausalWorld
recordings."""

# Each command imports the code that does its work when it runs, so that the command line
# (``--help``, completion, a usage error) starts without it.

from __future__ import annotations

import json
from dataclasses import replace
from pathlib import Path
from typing import Annotated

import typer

from cfdata import shell
from cfdata.export.config import ExportConfig
from cfdata.recording.config import RecordConfig
from cfdata.viz.config import ViewConfig

app = typer.Typer(no_args_is_help=True, help=__doc__)
Files = Annotated[list[Path], typer.Argument(help="recordings")]
Force = Annotated[bool, typer.Option(help="overwrite existing outputs")]


@app.callback()
def _root(version: Annotated[bool, shell.version_option("cfdata")] = False) -> None:
    """Recording commands."""


@app.command()
@shell.needs(*shell.SIMULATE)
@shell.config_command(RecordConfig)
def record(
    config: RecordConfig,
    force: Force = False,
    as_json: Annotated[bool, typer.Option("--json", help="print the summaries as JSON")] = False,
) -> None:
    """Record CausalWorld rollouts and interventions into MCAP."""
    from cfdata.recording.recorder import identical_notice
    from cfdata.recording.recorder import record as run

    with shell.guard("finished episodes are kept in the .partial file(s)"):
        config = config.validate()
        with shell.counter(f"recording {config.mode}", config.count) as advance:
            paths = run(config, progress=advance, force=force)
        notice = identical_notice(config, paths)
    if notice is not None:
        typer.echo(notice, err=True)
    if as_json:
        from cfdata.reports.summary import summaries

        typer.echo(json.dumps(summaries(paths), indent=2))
        return
    for p in paths:
        typer.echo(str(p))


@app.command()
@shell.needs(*shell.READ, "pyarrow")
def fetch(
    uri: Annotated[str, typer.Argument(help="a manifest or recording: s3://, gs://, file://, ...")],
    out: Annotated[Path, typer.Option(help="local folder")] = Path("recordings"),
) -> None:
    """Copy a recording, or a manifest and its shards, from a pyarrow.fs filesystem."""
    from cfdata.datasets.remote import fetch as run

    with shell.guard():
        typer.echo(str(run(uri, out)))


@app.command()
@shell.needs(*shell.READ)
def info(
    files: Files,
    as_json: Annotated[bool, typer.Option("--json", help="print JSON")] = False,
    card: Annotated[bool, typer.Option("--card", help="print each file's dataset card")] = False,
    stats: Annotated[
        bool, typer.Option("--stats", help="per-value statistics of observations and actions")
    ] = False,
) -> None:
    """Counts of episodes, triplets, steps and interventions; task, mode, completeness."""
    from cfdata.reports.summary import summaries, summary_table

    with shell.guard():
        rows = summaries(files)
        if stats:
            from cfdata.reports.summary import print_stats

            return print_stats(files, as_json)
        if card:
            from cfdata.datasets.sources import expand
            from cfdata.format.reader import open_recording
            from cfdata.reports.card import card as make_card

            typer.echo("\n".join(make_card(open_recording(f)) for f in expand(files)))
            return
    if as_json:
        typer.echo(json.dumps(rows[0] if len(rows) == 1 else rows, indent=2))
    else:
        summary_table(rows)


@app.command()
@shell.needs(*shell.READ)
def validate(
    files: Files,
    resimulate: Annotated[int, typer.Option(help="replay N episodes per file")] = 0,
    as_json: Annotated[bool, typer.Option("--json", help="print JSON")] = False,
) -> None:
    """Check integrity and invariants; --resimulate N replays episodes (deviation 0 expected)."""
    from cfdata.recording.validate import validate_files

    show = None if as_json else (lambda r: typer.echo(r.describe()))
    total = resimulate * len(files) if resimulate > 0 else None
    with shell.guard(), shell.counter("re-simulating", total) as advance:
        reports = validate_files(files, resimulate, on_report=show, progress=advance)
    if as_json:
        typer.echo(json.dumps([r.to_json() for r in reports], indent=2))
    if not all(r.ok for r in reports):
        raise typer.Exit(code=1)


@app.command()
@shell.needs(*shell.READ)
def recover(
    file: Annotated[Path, typer.Argument(help="a .partial (or damaged) recording")],
    out: Annotated[
        Path | None, typer.Option(help="output (default: the name without .partial)")
    ] = None,
    force: Force = False,
    as_json: Annotated[bool, typer.Option("--json", help="print the summary as JSON")] = False,
) -> None:
    """Rewrite a partial recording as a clean indexed file (and re-read it)."""
    from cfdata.format.recover import recover as run

    with shell.guard():
        rec = run(file, out, force=force)
        s = rec.summary()
    if as_json:
        typer.echo(json.dumps(s, indent=2))
        return
    typer.echo(f"{rec.path}: {s['episodes']} episodes, {s['triplets']} triplets recovered")


@app.command()
@shell.needs(*shell.READ, "pyarrow")
@shell.config_command(ExportConfig)
def export(files: Files, config: ExportConfig) -> None:
    """Write recordings as Parquet tables (steps, triplets, interventions) or a Minari dataset."""
    from cfdata.export.run import run_export

    with shell.guard():
        result = run_export(files, config.validate())
    typer.echo(result)


@app.command()
@shell.needs(*shell.READ, "rerun")
@shell.config_command(ViewConfig)
def view(file: Annotated[Path, typer.Argument(help="a recording")], config: ViewConfig) -> None:
    """Write a Rerun recording of FILE: factual and counterfactual windows side by side."""
    from cfdata.viz.rrd import open_viewer
    from cfdata.viz.serve import check_ports, serve
    from cfdata.viz.view import view as run

    with shell.guard():
        if config.serve:  # before the work: a port in use is said at once
            check_ports(config.bind, config.port, config.grpc_port)
        r = run(replace(config, file=file))
        typer.echo(f"{r.out}: {r.windows} windows, {r.steps} steps; open it with: rerun {r.out}")
        if config.spawn:
            open_viewer(r.out)
        if config.serve:
            serve(r.out, config.bind, config.port, config.grpc_port)


def main() -> None:
    shell.run_app(app)
