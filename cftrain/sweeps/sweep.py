"""``cftrain sweep``: a grid of training runs (:mod:`cftrain.sweeps.config`), each trial the run
folder a plain ``cftrain sac`` writes, then evaluated and reported.

A trial trains with :func:`cftrain.training.sac.train` in ``OUT/ARM-sSEED`` (resumed from its last
checkpoint when the folder holds one), then runs the sweep's evaluations there (kept protocol by
protocol, resumed). A killed sweep is started again with the same command: finished trials are
skipped (their checkpoints and scores are on disk), the others resume where their last
checkpoint left them. Locally the trials run one after another; with ``--ray`` they are Ray Tune
trials with ``cpus_per_trial`` CPUs each (Tune's own state in ``OUT/.tune``). The sweep folder
must be on a filesystem every node reaches.

At the end ``OUT/report`` holds ``cftrain report`` over the finished trials' P-protocol scores
and, when the sweep evaluates confounder protocols, the robustness report (paired differences
against the first arm).
"""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import dataclass
from pathlib import Path

from cfdata.base import jsonfile
from cfdata.base.errors import CfdataError
from cfdata.base.lock import output_lock
from cftrain.analysis import report, robustness
from cftrain.common.runfolder import fixed_fields
from cftrain.sweeps.config import SweepConfig
from cftrain.sweeps.trial import is_finished, run_trial

STATE = "sweep.json"


@dataclass(frozen=True)
class SweepResult:
    out: Path
    finished: tuple[str, ...]
    ran: tuple[str, ...]
    report: Path | None


def sweep(
    cfg: SweepConfig,
    ray: str | None = None,
    progress: Callable[[int], None] | None = None,
    on_start: Callable[[int], None] | None = None,
) -> SweepResult:
    """Run every unfinished trial of ``cfg`` (locally, or on Ray Tune at ``ray``), then report.

    ``on_start(total)`` with the number of trials, ``progress(n)`` as trials finish (the
    finished ones first)."""
    out = cfg.out
    with output_lock(out):
        _check_state(cfg)
        todo = [t for t in cfg.trials if not is_finished(cfg, t)]
        if on_start is not None:
            on_start(len(cfg.trials))
        if progress is not None and len(todo) < len(cfg.trials):
            progress(len(cfg.trials) - len(todo))
        if todo and ray is not None:
            # gymnasium, ray: imported where used, not at start-up
            from cftrain.sweeps.ray_tune import run_on_tune

            run_on_tune(cfg, todo, ray, progress)
        else:
            for trial in todo:
                run_trial(cfg, trial)
                if progress is not None:
                    progress(1)
        finished = tuple(t.name for t in cfg.trials if is_finished(cfg, t))
        report = _report(cfg) if finished else None
    return SweepResult(out, finished, tuple(t.name for t in todo), report)


#: The key of ``sweep.json`` that holds the ``[primary]`` declaration (null: none); no trial
#: name (``ARM-sSEED``) can take it.
PRIMARY = "[primary]"


def _check_state(cfg: SweepConfig) -> None:
    """``OUT/sweep.json`` names the trials and their configs, and the declared ``[primary]``
    contrast; another grid or another primary in the same folder is refused before anything
    runs (a changed trial would also be refused by its run folder; a primary chosen after the
    results would not be primary)."""
    state = {t.name: t.config.to_json() for t in cfg.trials}
    primary = cfg.primary.to_json() if cfg.primary is not None else None
    path = cfg.out / STATE
    if path.is_file():
        try:
            saved = jsonfile.read(path)
        except (OSError, ValueError) as exc:
            raise CfdataError(f"{path}: unreadable ({exc})") from None
        if not isinstance(saved, dict):
            raise CfdataError(f"{path}: not a sweep's state")
        changed = [
            n for n in state if n in saved and fixed_fields(saved[n]) != fixed_fields(state[n])
        ]
        if changed:
            raise CfdataError(
                f"{cfg.out} holds a sweep whose trials {changed} had other settings; use another "
                "out folder (finished trials are never retrained under a new config)"
            )
        if PRIMARY in saved and saved[PRIMARY] != primary:
            raise CfdataError(
                f"{cfg.out} holds a sweep whose [primary] is {_contrast(saved[PRIMARY])}, not "
                f"{_contrast(primary)}; the primary contrast is declared before the sweep runs: "
                "use another out folder"
            )
        state = {**saved, **state}
    cfg.out.mkdir(parents=True, exist_ok=True)
    jsonfile.write(path, {**state, PRIMARY: primary})


def _contrast(data) -> str:
    if isinstance(data, dict) and {"arm", "baseline", "protocol"} <= set(data):
        return f"{data['arm']} minus {data['baseline']} on {data['protocol']}"
    return "none" if data is None else repr(data)


def _report(cfg: SweepConfig) -> Path | None:
    """``OUT/report`` over the finished trials' evaluations (None: the sweep evaluates none)."""

    if cfg.eval is None and cfg.eval_confounders is None:
        return None
    folders = [cfg.folder(t) for t in cfg.trials if is_finished(cfg, t)]
    out = cfg.out / "report"
    if cfg.eval is not None:
        report.write_report(report.aggregate(report.load_scores(folders)), out)
    if cfg.eval_confounders is not None:
        base = cfg.primary.baseline if cfg.primary else cfg.trials[0].arm
        robustness.write_report(folders, out, baseline=base, primary=cfg.primary)
    return out
