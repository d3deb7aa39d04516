"""One trial of a sweep: trained (or resumed) into its run folder, then evaluated; run the same
way by the local loop (:mod:`cftrain.sweeps.sweep`) and by a Ray Tune trial
(:mod:`cftrain.sweeps.ray_tune`)."""

from __future__ import annotations

from dataclasses import replace

from cftrain.common.runfolder import RunFolder
from cftrain.sweeps.config import SweepConfig, Trial


def is_finished(cfg: SweepConfig, trial: Trial) -> bool:
    """Trained to its steps and, where the sweep evaluates, evaluated (final score files)."""
    run = RunFolder(cfg.folder(trial))
    latest = run.latest()
    if latest is None or latest[0] < trial.config.steps:
        return False
    step = latest[1].name
    wanted = []
    if cfg.eval is not None:
        wanted.append(run.root / "eval" / step / "scores.json")
    if cfg.eval_confounders is not None:
        wanted.append(run.root / "eval" / step / "confounder_scores.json")
    return all(p.is_file() for p in wanted)


def run_trial(cfg: SweepConfig, trial: Trial) -> dict:
    """Train (or resume) one trial, then evaluate its last checkpoint; returns its summary."""
    # gymnasium: imported where used, not at start-up
    from cftrain.evaluation.confounder_eval import evaluate_run
    from cftrain.evaluation.output import run_eval
    from cftrain.training.sac import train

    folder = cfg.folder(trial)
    resume = RunFolder(folder).config.is_file()
    result = train(trial.config, folder, resume=resume)
    summary: dict = {"trial": trial.name, "steps": result.steps}
    if cfg.eval is not None:
        scores = run_eval(replace(cfg.eval, run=folder, resume=True)).scores
        summary["eval"] = {p: s["full_integrated"]["mean"] for p, s in scores.items()}
    if cfg.eval_confounders is not None:
        path = evaluate_run(replace(cfg.eval_confounders, run=folder, resume=True))
        summary["eval_confounders"] = str(path)
    return summary
