"""Does the residual SAC learn past the pretrained actor? Long runs, resumable, one per core.

    python benchmarks/residual_learn.py --jobs 2                 # picking and pushing, 3 seeds
    python benchmarks/residual_learn.py --tasks picking --seeds 0 --steps 20000   # a pilot

Per task and seed: ``cftrain sac --variant intervene --rep-mode none --residual`` (the
``substep`` form, the settings of ``cftrain sac`` unless given here), its confounders drawn per
episode from the task's range (picking: mass 0.05-0.13 kg, the range where the squeeze found
value, 834-step episodes; pushing: mass 0.015-0.4 kg, 300 steps; friction 0.3-1.2 on both), its
deterministic policy scored every ``--score-every`` steps (``RUN/scores.csv``). Then ``cftrain
eval-confounders`` of its last checkpoint on ``--episodes`` seeded episodes of that range, and
the pretrained actor on the same episodes: the gain (agent minus actor) per seed and episode,
with the two-way (seed + episode) random-effects 95% interval of its mean
(``cftrain.analysis.stats.two_way_interval``). Each run is a ``cftrain`` process of its own
(``--threads 1``), ``--jobs`` at a time; a finished run or evaluation is kept and a killed one
resumes, so the command can be run again until it is done. Writes ``OUT/learned.json`` (one entry
per task with ``task``, ``seeds``, ``steps``, ``actor``, ``agent``, ``gain``, ``ci95``) and
``OUT/learned-TASK.png`` (each seed's periodic scores against steps, the actor's level).
"""

from __future__ import annotations

import argparse
import subprocess
import sys
from concurrent.futures import ThreadPoolExecutor
from pathlib import Path

import numpy as np

from cfdata.base import jsonfile

SETTINGS = {
    "picking": ("block_mass=0.05:0.13,floor_friction=0.3:1.2", 834),
    "pushing": ("block_mass=0.015:0.4,floor_friction=0.3:1.2", 300),
}


def _bin(name: str) -> str:
    return str(Path(sys.executable).parent / name)


def _run(cmd: list) -> None:
    subprocess.run([str(x) for x in cmd], check=True)


def train_and_evaluate(task: str, seed: int, args: argparse.Namespace) -> Path:
    """One run trained (or resumed) and its last checkpoint evaluated; its scores file."""
    ranges, horizon = SETTINGS[task]
    run = args.out / f"{task}-s{seed}"
    last = run / f"checkpoints/step-{args.steps:09d}/sac.zip"
    if not last.is_file():
        cmd = [_bin("cftrain"), "sac", "--task", task, "--variant", "intervene"]
        cmd += ["--rep-mode", "none", "--residual", "--confounder-range", ranges]
        cmd += ["--episode-steps", horizon, "--steps", args.steps, "--seed", seed]
        cmd += ["--checkpoint-every", args.checkpoint_every, "--threads", 1]
        cmd += ["--score-every", args.score_every, *args.sac, "--out", run]
        _run([*cmd, *(["--resume"] if (run / "config.json").is_file() else [])])
    found = run / f"eval/step-{args.steps:09d}/confounder_scores.json"
    if not found.is_file():
        cmd = [_bin("cftrain"), "eval-confounders", run, "--protocols", f"in-range@{ranges}"]
        _run([*cmd, "--episodes", args.episodes, "--resume"])
    return found


def actor_scores(task: str, args: argparse.Namespace) -> np.ndarray:
    """The pretrained actor on the evaluation's seeded episodes (E,)."""
    from cfdata.sim.actors import PretrainedActor
    from cfdata.sim.ranges import parse_ranges
    from cftrain.evaluation.confounder_eval import evaluate_confounders
    from cftrain.evaluation.protocols import ConfounderProtocol

    ranges, horizon = SETTINGS[task]
    path = args.out / f"actor-{task}.json"
    if not path.is_file():
        protocol = ConfounderProtocol("in-range", parse_ranges(ranges))
        found = evaluate_confounders(
            PretrainedActor(task), (protocol,), args.episodes, 0, task, steps=horizon
        )
        jsonfile.write(path, found)
    return np.array([e["full_integrated"] for e in jsonfile.read(path)["in-range"]["episodes"]])


def summary(task: str, files: list[Path], args: argparse.Namespace) -> dict:
    from cftrain.analysis.stats import two_way_interval

    actor = actor_scores(task, args)
    entries = [jsonfile.read(f)["protocols"]["in-range"] for f in files]
    agent = np.array([[e["full_integrated"] for e in x["episodes"]] for x in entries])  # (S, E)
    gain = agent - actor[None, :]
    ci = two_way_interval(gain) if len(files) > 1 else None
    return {
        "task": task,
        "seeds": list(args.seeds),
        "steps": args.steps,
        "episodes": len(actor),
        "actor": float(actor.mean()),
        "agent": float(agent.mean()),
        "gain": float(gain.mean()),
        "ci95": None if ci is None else [float(ci[0]), float(ci[1])],
        "gain_per_seed": [float(g) for g in gain.mean(axis=1)],
        "changed_fraction": [x.get("changed_fraction") for x in entries],
        "torque_change": [x.get("torque_change") for x in entries],
    }


def curve(task: str, args: argparse.Namespace) -> Path:
    """Each seed's periodic scores against steps, less its first row (the actor on that run's
    score episodes, before any update): the gain on the fixed episodes as training goes."""
    import csv

    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    fig, ax = plt.subplots(figsize=(6, 3.5))
    for seed in args.seeds:
        path = args.out / f"{task}-s{seed}" / "scores.csv"
        if path.is_file():
            with open(path) as f:
                rows = list(csv.DictReader(f))
            first = float(rows[0]["score"])
            gain = [float(r["score"]) - first for r in rows]
            ax.plot([int(r["step"]) for r in rows], gain, marker=".", label=f"seed {seed}")
    ax.axhline(0.0, color="k", ls="--", lw=1, label="the actor")
    ax.set(
        xlabel="steps",
        ylabel="minus the actor (5 fixed episodes)",
        title=f"residual SAC, {task}: the deterministic policy",
    )
    ax.legend(fontsize=7)
    fig.tight_layout()
    out = args.out / f"learned-{task}.png"
    fig.savefig(out, dpi=120)
    plt.close(fig)
    return out


def main() -> None:
    ap = argparse.ArgumentParser()
    ap.add_argument("--tasks", nargs="+", default=list(SETTINGS), choices=list(SETTINGS))
    ap.add_argument("--seeds", nargs="+", type=int, default=[0, 1, 2])
    ap.add_argument("--steps", type=int, default=200_000)
    ap.add_argument("--checkpoint-every", type=int, default=10_000)
    ap.add_argument("--score-every", type=int, default=10_000)
    ap.add_argument("--episodes", type=int, default=40, help="paired evaluation episodes")
    ap.add_argument("--jobs", type=int, default=1, help="runs at once (one core each)")
    ap.add_argument("--sac", nargs=argparse.REMAINDER, default=[], help="more cftrain sac options")
    ap.add_argument("--out", type=Path, default=Path("runs/residual-learn"))
    args = ap.parse_args()
    args.out.mkdir(parents=True, exist_ok=True)
    jobs = [(t, s) for t in args.tasks for s in args.seeds]
    with ThreadPoolExecutor(args.jobs) as pool:
        files = dict(zip(jobs, pool.map(lambda j: train_and_evaluate(*j, args), jobs), strict=True))
    path = args.out / "learned.json"
    learned = jsonfile.read(path) if path.is_file() else {}
    for task in args.tasks:
        learned[task] = summary(task, [files[task, s] for s in args.seeds], args)
        curve(task, args)
        print(learned[task], flush=True)
    jsonfile.write(path, learned)


if __name__ == "__main__":
    main()
