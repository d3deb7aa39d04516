"""The one writer of a ``cftrain eval``'s outputs: under the output folder's lock, the protocol
log (each finished protocol, for ``--resume``), then ``scores.json`` and ``scores.png``.
:func:`cftrain.evaluation.evaluate.evaluate` computes; this writes."""

from __future__ import annotations

from pathlib import Path

from cfdata.base.lock import output_lock
from cftrain.common.config import EvalConfig
from cftrain.evaluation.evaluate import EvalResult, evaluate, subject_of
from cftrain.evaluation.protocol_log import ProtocolLog


def run_eval(cfg: EvalConfig, progress=None) -> EvalResult:
    """``cftrain eval``: evaluate (finished protocols kept as they finish; with ``cfg.resume``
    those of an interrupted evaluation are not run again), then write ``scores.json`` and
    ``scores.png`` into the output folder. ``progress(1)`` after each episode."""
    cfg = cfg.validate()
    resolved, subject = subject_of(cfg)
    with output_lock(subject.out):
        log = ProtocolLog.open(
            subject.out / "scores.json", subject.identity(resolved), cfg.resume, cfg.force
        )
        if log.complete is None:
            result = evaluate(resolved, progress, log, subject)
            log.complete = log.finish(result.content, list(resolved.protocols))
        scores = {p: log.complete["protocols"][p] for p in resolved.protocols}
        plot_scores(scores, subject.label, subject.out)
    return EvalResult(subject.label, scores, subject.out, log.complete)


def plot_scores(scores: dict, label: str, out: Path) -> None:
    """``scores.png``: full-integrated fractional success per protocol."""
    # matplotlib, PIL: imported where used, not at start-up
    import matplotlib

    matplotlib.use("Agg")
    # matplotlib, PIL: imported where used, not at start-up
    import matplotlib.pyplot as plt

    names = list(scores)
    means = [scores[p]["full_integrated"]["mean"] for p in names]
    fig, ax = plt.subplots(figsize=(max(4, 0.6 * len(names) + 1), 3.2))
    ax.bar(names, means)
    ax.set_ylim(0, 1)
    ax.set_ylabel("full-integrated fractional success")
    ax.set_title(label)
    fig.tight_layout()
    fig.savefig(out / "scores.png", dpi=100)
    plt.close(fig)
