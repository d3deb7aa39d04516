"""``cftrain``: SAC agents reading the causal representation, and their evaluation."""

from __future__ import annotations

import json
from dataclasses import replace
from pathlib import Path
from typing import Annotated

import typer
from rich.progress import TextColumn

from cfdata._cli import console, fail, progress_bar
from cfdata.errors import CfdataError, ConfigError
from cfdata.tasks import SKIP_FRAME, TASKS
from cftrain.config import RepMode, SACConfig, TrainConfig, Variant

app = typer.Typer(add_completion=False, no_args_is_help=True, help=__doc__)
_SAC = SACConfig()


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


@app.command()
def sac(
    variant: Annotated[Variant, typer.Option(help="training variant")] = Variant.INTERVENE,
    task: Annotated[str, typer.Option(help="pushing or picking")] = "pushing",
    steps: Annotated[int, typer.Option(help="environment steps in all")] = 7_000_000,
    cf_model: Annotated[
        Path | None,
        typer.Option(help="a `cfmodels fit` folder (cf-intervene, causalcf-iter, transfer)"),
    ] = None,
    rep_mode: Annotated[RepMode, typer.Option(help="constant or episode")] = RepMode.CONSTANT,
    seed: Annotated[int, typer.Option(help="seed of SAC and the environment")] = 0,
    out: Annotated[Path, typer.Option(help="run folder")] = Path("runs/sac/run"),
    gamma: Annotated[float, typer.Option()] = _SAC.gamma,
    tau: Annotated[float, typer.Option()] = _SAC.tau,
    ent_coef: Annotated[float, typer.Option(help="fixed entropy coefficient")] = _SAC.ent_coef,
    lr: Annotated[float, typer.Option(help="learning rate")] = _SAC.learning_rate,
    buffer_size: Annotated[int, typer.Option()] = _SAC.buffer_size,
    learning_starts: Annotated[int, typer.Option()] = _SAC.learning_starts,
    batch_size: Annotated[int, typer.Option()] = _SAC.batch_size,
    iter_start: Annotated[int, typer.Option(help="causalcf-iter: first refit")] = 1_500_000,
    iter_every: Annotated[int, typer.Option(help="causalcf-iter: steps between refits")] = 500_000,
    iter_triplets: Annotated[int, typer.Option(help="causalcf-iter: triplets per refit")] = 40,
    iter_epochs: Annotated[int, typer.Option(help="causalcf-iter: epochs per refit")] = 5,
    checkpoint_every: Annotated[int, typer.Option(help="steps between checkpoints")] = 100_000,
    save_replay_buffer: Annotated[
        bool, typer.Option(help="store the buffer with checkpoints")
    ] = False,
    threads: Annotated[int, typer.Option(help="torch threads")] = 1,
    device: Annotated[str, typer.Option(help="auto, cpu or cuda")] = "auto",
    resume: Annotated[bool, typer.Option(help="continue the run in --out")] = False,
    force: Annotated[bool, typer.Option(help="start over in a folder that holds a run")] = False,
) -> None:
    """Train SAC on a variant (the paper's settings by default); checkpoints, resumes."""
    from cftrain.train import train

    try:
        cfg = TrainConfig(
            task=task,
            variant=variant,
            steps=steps,
            seed=seed,
            sac=replace(
                _SAC,
                gamma=gamma,
                tau=tau,
                ent_coef=ent_coef,
                learning_rate=lr,
                buffer_size=buffer_size,
                learning_starts=learning_starts,
                batch_size=batch_size,
            ),
            cf_model=cf_model,
            rep_mode=rep_mode,
            iter_start=iter_start,
            iter_every=iter_every,
            iter_triplets=iter_triplets,
            iter_epochs=iter_epochs,
            checkpoint_every=checkpoint_every,
            save_replay_buffer=save_replay_buffer,
            threads=threads,
            device=device,
        ).validate()
        with progress_bar(TextColumn("{task.fields[info]}")) as bar:
            job = bar.add_task(f"sac {variant.value}", total=steps, info="")

            def advance(done: int, success: float | None) -> None:
                speed = bar.tasks[0].speed or 0.0
                recent = f"success(100) {success:.2f}" if success is not None else ""
                bar.update(job, completed=done, info=f"{speed:.0f} steps/s {recent}")

            result = train(cfg, out, resume=resume, force=force, progress=advance)
    except CfdataError as exc:
        raise fail(exc) from None
    except KeyboardInterrupt:
        console.print(f"interrupted: checkpoints are kept; continue with --resume --out {out}")
        raise typer.Exit(code=130) from None
    typer.echo(f"{result.run.root}: {result.steps} steps, {result.iterations} CF refits")


@app.command("eval")
def evaluate(
    run: Annotated[Path | None, typer.Argument(help="a `cftrain sac` run folder")] = None,
    checkpoint: Annotated[
        int | None, typer.Option(help="checkpoint step (default: the latest)")
    ] = None,
    actor: Annotated[
        str | None, typer.Option(help="evaluate `pretrained` (CausalWorld's actor) instead")
    ] = None,
    task: Annotated[str, typer.Option(help="task, with --actor")] = "pushing",
    protocols: Annotated[str, typer.Option(help="comma-separated, e.g. P0,P5")] = ",".join(
        f"P{i}" for i in range(12)
    ),
    episodes: Annotated[int, typer.Option(help="episodes per protocol")] = 200,
    seed: Annotated[int, typer.Option(help="seed of the pipeline and protocols")] = 0,
    out: Annotated[Path | None, typer.Option(help="output folder")] = None,
) -> None:
    """Evaluate a run's checkpoint (or the pretrained actor) on the protocols P0-P11."""
    from cftrain import evaluate as ev
    from cftrain.runfolder import RunFolder

    try:
        if (run is None) == (actor is None):
            raise ConfigError("give a run folder or --actor pretrained")
        if actor is not None:
            if actor != "pretrained":
                raise ConfigError(f"unknown actor {actor!r}; only 'pretrained'")
            policy, label = ev.pretrained_policy(task), f"pretrained {task}"
            out = out or Path("runs/eval") / f"pretrained-{task}"
        else:
            folder = RunFolder(run)
            if not folder.config.is_file():
                raise ConfigError(f"{run}: not a cftrain run folder")
            config = json.loads(folder.config.read_text())
            task = config["task"]
            latest = folder.latest()
            if latest is None:
                raise ConfigError(f"{run}: no checkpoint yet")
            step = checkpoint if checkpoint is not None else latest[0]
            path = folder.checkpoint(step)
            if not (path / "sac.zip").is_file():
                raise ConfigError(f"{run}: no checkpoint at step {step}")
            label = config["variant"] + (" episode" if config["rep_mode"] == "episode" else "")
            out = out or folder.root / "eval" / path.name
        cfg = ev.EvalConfig(
            task=task, protocols=tuple(protocols.split(",")), episodes=episodes, seed=seed
        )
        meta = {"label": label, "task": task, "seed": seed, "run": str(run) if run else None}
        if actor is not None:
            scores = ev.evaluate_policy(policy, cfg)
        elif config["rep_mode"] == "episode":
            cf_dir = path / "cf" if (path / "cf").is_dir() else Path(config["cf_model"])
            scores, deviation = ev.evaluate_episode_agent(path, cf_dir, cfg)
            meta["probe_start_deviation"] = deviation
        else:
            scores = ev.evaluate_policy(ev.agent_policy(path), cfg)
        ev.write_scores(scores, meta, out)
    except CfdataError as exc:
        raise fail(exc) from None
    for name, s in scores.items():
        fi = s["full_integrated"]
        typer.echo(f"{name}: full-integrated {fi['mean']:.3f} +- {fi['std']:.3f}")
    typer.echo(str(out / "scores.json"))


@app.command()
def report(
    runs: Annotated[list[Path], typer.Argument(help="run folders or scores.json files")],
    out: Annotated[Path, typer.Option(help="output folder")] = Path("runs/report"),
    metric: Annotated[
        str, typer.Option(help="full_integrated, last or last_integrated")
    ] = "full_integrated",
) -> None:
    """Aggregate evaluations by variant across seeds (mean +- std): Markdown, JSON, chart."""
    from cftrain.report import aggregate, load_scores, markdown, write_report

    try:
        table = aggregate(load_scores(runs), metric)
        write_report(table, out)
    except CfdataError as exc:
        raise fail(exc) from None
    typer.echo(markdown(table))


def main() -> None:
    app()
