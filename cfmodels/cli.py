"""``cfmodels``: fit the counterfactual model, evaluate it, export the causal representation."""

from __future__ import annotations

import json
from dataclasses import replace
from pathlib import Path
from typing import Annotated

import typer
from rich.progress import TextColumn

from cfdata._cli import Limit, PickSeed, Spawn, Triplets, console, fail, progress_bar
from cfdata.errors import CfdataError
from cfdata.layout import LAYOUT

app = typer.Typer(add_completion=False, no_args_is_help=True, help=__doc__)

Files = Annotated[list[str], typer.Argument(help="recordings: files, folders or globs")]
CacheDir = Annotated[
    Path | None, typer.Option(help="triplet cache (default $CFMODELS_CACHE or ~/.cache/causalcf)")
]


@app.callback()
def _root() -> None:
    """Counterfactual model commands."""


@app.command()
def fit(
    files: Files,
    out: Annotated[Path, typer.Option(help="model folder")] = Path("runs/cf/default"),
    preset: Annotated[str, typer.Option(help="paper or default")] = "default",
    epochs: Annotated[int | None, typer.Option(help="epochs (default: the preset's)")] = None,
    batch_size: Annotated[int | None, typer.Option(help="triplets per batch")] = None,
    lr: Annotated[float | None, typer.Option(help="Adam learning rate")] = None,
    hidden: Annotated[int | None, typer.Option(help="H, the width of U per object")] = None,
    reconstruct_b: Annotated[
        float | None, typer.Option(help="weight of reconstructing B from (A, U)")
    ] = None,
    contrastive: Annotated[
        float | None, typer.Option(help="weight of InfoNCE between U(AB) and U(CD)")
    ] = None,
    val_fraction: Annotated[float, typer.Option(help="random validation fraction")] = 0.15,
    holdout: Annotated[
        str, typer.Option(help="confounder whose highest values are held out; auto or none")
    ] = "auto",
    holdout_fraction: Annotated[float, typer.Option(help="fraction held out")] = 0.1,
    seed: Annotated[int, typer.Option(help="seed of the split, init and batch order")] = 0,
    device: Annotated[str, typer.Option(help="auto, cpu or cuda")] = "auto",
    resume: Annotated[bool, typer.Option(help="continue the fit in --out")] = False,
    force: Annotated[bool, typer.Option(help="start over in a folder that holds a fit")] = False,
    init: Annotated[
        Path | None, typer.Option(help="start from this model folder's weights (same preset)")
    ] = None,
    cache_dir: CacheDir = None,
) -> None:
    """Fit the CF model on recorded triplets; writes model, metrics, curves, causal_rep.npy."""
    from cfmodels.config import preset as make_preset
    from cfmodels.fit import fit as run

    try:
        overrides = {"batch_size": batch_size, "lr": lr, "epochs": epochs}
        cfg = make_preset(
            preset,
            **{k: v for k, v in overrides.items() if v is not None},
            val_fraction=val_fraction,
            holdout=holdout,
            holdout_fraction=holdout_fraction,
            seed=seed,
            device=device,
        )
        if hidden is not None:
            cfg = replace(cfg, model=replace(cfg.model, hidden=hidden))
        loss = {"reconstruct_b": reconstruct_b, "contrastive": contrastive}
        cfg = replace(
            cfg, loss=replace(cfg.loss, **{k: v for k, v in loss.items() if v is not None})
        )
        with progress_bar(TextColumn("{task.fields[losses]}")) as bar:
            job = bar.add_task("fitting", total=None, losses="")

            def advance(n: int, terms: dict[str, float]) -> None:
                bar.update(
                    job, advance=n, losses=" ".join(f"{k} {v:.4f}" for k, v in terms.items())
                )

            result = run(
                files,
                cfg.validate(),
                out,
                resume=resume,
                force=force,
                cache_dir=cache_dir,
                progress=advance,
                on_start=lambda total: bar.update(job, total=total),
                init=init,
            )
    except CfdataError as exc:
        raise fail(exc) from None
    except KeyboardInterrupt:
        console.print(f"interrupted: finished epochs are kept; continue with --resume --out {out}")
        raise typer.Exit(code=130) from None
    _print_summary(result.metrics)
    typer.echo(str(result.out))


def _print_summary(m: dict) -> None:
    ratio = m["val_mse_moving"] / m["copy_c_mse_moving"] if m["copy_c_mse_moving"] else float("nan")
    typer.echo(
        f"val_mse_moving {m['val_mse_moving']:.4g} vs copy-C {m['copy_c_mse_moving']:.4g} "
        f"(ratio {ratio:.3f}); U zeroed {m['u_zero_mse_moving']:.4g}, "
        f"shuffled {m['u_shuffled_mse_moving']:.4g}"
    )
    for key in ("u_probe_r2", "u_probe_r2_random_init", "ab_stats_probe_r2", "ab_regressor_r2"):
        if key in m:
            typer.echo(f"{key}: " + ", ".join(f"{k} {v:.3f}" for k, v in m[key].items()))


@app.command("eval")
def evaluate(
    files: Files,
    model: Annotated[Path, typer.Option(help="model folder made by `cfmodels fit`")],
    as_json: Annotated[bool, typer.Option("--json", help="print the metrics as JSON")] = False,
    seed: Annotated[int, typer.Option(help="seed of the U shuffle")] = 0,
    cache_dir: CacheDir = None,
) -> None:
    """Metrics of a fitted model on other recordings (all their triplets)."""
    from cfmodels import checkpoint, dataset
    from cfmodels.evaluate import evaluate as run

    try:
        loaded = checkpoint.load_model(model)
        data = dataset.load(files, cache_dir)
        checkpoint.check_layout(loaded, data.layout)
        metrics = run(loaded.model, data, seed)
    except CfdataError as exc:
        raise fail(exc) from None
    if as_json:
        typer.echo(json.dumps(metrics, indent=2))
        return
    typer.echo(f"{len(data)} triplets from {len(data.files)} file(s)")
    _print_summary(metrics)
    if "u_probe_r2_cv" in metrics:
        cv = metrics["u_probe_r2_cv"]
        typer.echo("u_probe_r2_cv: " + ", ".join(f"{k} {v:.3f}" for k, v in cv.items()))


@app.command()
def rep(
    files: Files,
    model: Annotated[Path, typer.Option(help="model folder made by `cfmodels fit`")],
    out: Annotated[Path, typer.Option(help="output .npy, (N, K*H) float32")] = Path("reps.npy"),
    force: Annotated[bool, typer.Option(help="overwrite --out")] = False,
    cache_dir: CacheDir = None,
) -> None:
    """U for every triplet of FILES (files in the order given, triplets in recording order)."""
    import numpy as np

    from cfmodels import dataset
    from cfmodels.rep import CausalRepresentation

    try:
        if out.exists() and not force:
            raise CfdataError(f"{out} exists; pass --force to overwrite it")
        representation = CausalRepresentation.load(model)
        data = dataset.load(files, cache_dir)
        from cfmodels.checkpoint import check_layout

        check_layout(representation.loaded, data.layout)
        u = representation.infer(data.ab)
        out.parent.mkdir(parents=True, exist_ok=True)
        np.save(out, u)
    except CfdataError as exc:
        raise fail(exc) from None
    typer.echo(f"{out}: {u.shape[0]} representations of {u.shape[1]} values")


@app.command()
def viz(
    file: Annotated[Path, typer.Argument(help="a recording with triplets")],
    model: Annotated[Path, typer.Option(help="model folder made by `cfmodels fit`")],
    out: Annotated[Path, typer.Option(help="output .rrd")] = Path("viz.rrd"),
    triplets: Triplets = None,
    limit: Limit = 20,
    seed: PickSeed = None,
    png: Annotated[
        Path | None, typer.Option(help="trajectory figure (default: --out with .png)")
    ] = None,
    no_png: Annotated[bool, typer.Option("--no-png", help="do not write the figure")] = False,
    spawn: Spawn = False,
    force: Annotated[bool, typer.Option(help="overwrite --out and the figure")] = False,
) -> None:
    """Write a Rerun recording of the model's counterfactual predictions against the truth."""
    from cfdata.viz.rrd import open_viewer, parse_indices
    from cfmodels.viz import viz as run

    figure = None if no_png else (png or out.with_suffix(".png"))
    try:
        r = run(model, file, out, parse_indices(triplets), limit, figure, force, seed)
        typer.echo(
            f"{r.out}: {r.triplets} triplets, mean per-step MSE {r.mean_error_z:.4g} ({r.units})"
            + (f"; figure {r.png}" if r.png else "")
        )
        typer.echo(f"open it with: rerun {r.out}")
        if spawn:
            open_viewer(r.out)
    except CfdataError as exc:
        raise fail(exc) from None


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
