"""What the ``cfmodels`` commands print: the fit's progress bar and the metrics summary."""

from __future__ import annotations

import contextlib
from collections.abc import Callable, Iterator

from cfdata import shell


@contextlib.contextmanager
def fit_progress() -> Iterator[tuple[Callable[[int, dict], None], Callable[[int], None]]]:
    """``(progress(n, running_terms), on_start(total_batches))`` driving one progress bar."""
    # rich: imported where used, not at start-up
    from rich.progress import TextColumn

    with shell.progress_bar(TextColumn("{task.fields[losses]}")) as bar:
        job = bar.add_task("fitting", total=None, losses="")

        def progress(n: int, terms: dict[str, float]) -> None:
            bar.update(job, advance=n, losses=" ".join(f"{k} {v:.4f}" for k, v in terms.items()))

        yield progress, lambda total: bar.update(job, total=total)


def _f(x: float | None) -> str:
    return "n/a" if x is None else f"{x:.4g}"


def summary_lines(m: dict) -> list[str]:
    """Prediction against copy-C, the U ablations and the probes, a line each; then the fit's
    warnings."""
    model = m.get("val_mse_moving")
    copy_c = m.get("copy_c_mse_moving")
    ratio = model / copy_c if model is not None and copy_c else None
    lines = [
        f"val_mse_moving {_f(model)} vs copy-C {_f(copy_c)} (ratio {_f(ratio)}); "
        f"U zeroed {_f(m.get('u_zero_mse_moving'))}, shuffled {_f(m.get('u_shuffled_mse_moving'))}"
    ]
    for key in (
        "u_probe_r2",
        "u_probe_r2_random_init",
        "ab_stats_probe_r2",
        "ab_regressor_r2",
        "u_probe_r2_cv",
    ):
        if key in m:
            lines.append(f"{key}: " + ", ".join(f"{k} {_f(v)}" for k, v in m[key].items()))
    for key in ("u_object_probe_r2", "u_object_probe_r2_random_init", "u_object_probe_r2_cv"):
        for block, r2 in m.get(key, {}).items():
            lines.append(
                f"{key} from {block}'s U: " + ", ".join(f"{k} {_f(v)}" for k, v in r2.items())
            )
    return lines + [f"warning: {w}" for w in m.get("warnings", [])]
