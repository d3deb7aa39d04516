"""``cftrain sweep --ray``: the unfinished trials of a sweep as Ray Tune trials.

Every trial is a grid point of one Tuner, with ``cpus_per_trial`` CPUs, retried when its worker
or node dies (the retry resumes from the trial's last checkpoint in its run folder); a trial
that fails on bad input (a :class:`CfdataError`, the same on every try) is reported, not
retried. Tune's own experiment state goes to ``OUT/.tune/run-K``; it is never restored with
``Tuner.restore`` (that unpickles it): a killed sweep is resumed from the run folders, by
starting it again. A trial runs in the driver's working folder, so relative paths mean the same
on every node (the sweep folder and the CF models must be on a filesystem they all reach).
"""

from __future__ import annotations

import os
from collections.abc import Callable

from ray import tune

from cfdata.base.errors import CfdataError
from cfdata.recording.ray_backend import MAX_RETRIES, connect
from cftrain.sweeps.config import SweepConfig, Trial
from cftrain.sweeps.trial import run_trial


def _next_run(cfg: SweepConfig) -> str:
    root = cfg.out / ".tune"
    k = 1
    while (root / f"run-{k}").exists():
        k += 1
    return f"run-{k}"


def run_on_tune(
    cfg: SweepConfig, todo: list[Trial], address: str, progress: Callable[[int], None] | None
) -> None:
    """Run ``todo`` as Tune trials on the cluster at ``address``; one line if any fails."""
    connect(address)
    trials = {t.name: t for t in cfg.trials}
    cwd = os.getcwd()  # relative paths (out, cf_model) mean what they mean here

    def trainable(params: dict) -> None:
        os.chdir(cwd)  # Tune starts a trial in a folder of its own
        try:
            tune.report(run_trial(cfg, trials[params["trial"]]))
        except CfdataError as exc:  # bad input, the same on every retry: reported, not retried
            tune.report({"cfdata_error": str(exc)})

    tuner = tune.Tuner(
        tune.with_resources(trainable, {"cpu": cfg.cpus_per_trial}),
        param_space={"trial": tune.grid_search([t.name for t in todo])},
        run_config=tune.RunConfig(
            name=_next_run(cfg),
            storage_path=str((cfg.out / ".tune").resolve()),
            failure_config=tune.FailureConfig(max_failures=MAX_RETRIES),
            callbacks=[Advance(progress)],
            verbose=0,
        ),
    )
    results = tuner.fit()
    failed = [
        (r.config["trial"], (r.metrics or {}).get("cfdata_error") or _reason(r.error))
        for r in results
        if r.error is not None or (r.metrics or {}).get("cfdata_error")
    ]
    if failed:
        name, why = failed[0]
        raise CfdataError(f"trial {name} failed: {why} ({len(failed)} of {len(todo)} failed)")


class Advance(tune.Callback):
    """Moves the driver's progress bar by one per finished trial. Tune pickles its run config
    (``tuner.pkl``); the bar, which holds locks, stays out of the pickle (only the driver's
    callback calls it)."""

    def __init__(self, progress: Callable[[int], None] | None) -> None:
        self.progress = progress

    def __getstate__(self) -> dict:
        return {"progress": None}

    def on_trial_complete(self, iteration, trials, trial, **info) -> None:
        if self.progress is not None:
            self.progress(1)


def _reason(error: BaseException) -> str:
    """Our own error's message, or the last line of what Tune hands back (the traceback's)."""
    cause = getattr(error, "cause", None)
    if isinstance(cause, CfdataError):
        return str(cause)
    text = str(error).strip()
    lines = [ln for ln in text.splitlines() if ln.strip()]
    return lines[-1] if lines else type(error).__name__
