"""The residual agent's forms: at r = 0 (no learning), does the torque form start where the
pretrained actor is; trained, does each form reach the motors?

    python benchmarks/residual_check.py              # r = 0, pushing and picking: 12 min
    python benchmarks/residual_check.py --trained    # SAC in each form, 20k steps: 20 min

On the map's grid cells (``benchmarks/voi_map.py``'s pushing and picking settings, their
horizons and seeded episodes), the pretrained actor and each residual form with a zero agent
(``cftrain.common.agent.Residual``, r = 0 on every step) are scored on the same episodes. The
``target`` form at r = 0 sends the actor's own action (its scores equal the actor's); the
``torque`` form holds the actor's joint error to two saturation errors, which leaves its torque on
the step's first sub-step as it was but can lower it on the step's later sub-steps (the
manipulation check, exact over every sub-step, measures it); the ``substep`` form at r = 0 is the
actor bit for bit (tested). Writes
``OUT/residual-check.json``: per task the paired difference zero-torque-residual minus actor (mean,
95% interval over episodes, the share of episodes whose scores differ by more than 1e-4) and the
torque form's changed fraction at r = 0 on its own states.

``--trained``: a residual SAC in each form (``cftrain sac --variant intervene --rep-mode none
--residual --residual-form FORM``, pushing, 300-step episodes, mass 0.015-0.4 kg and friction
0.3-1.2 drawn per episode, seed 0, ``--train-steps`` steps), each evaluated by ``cftrain
eval-confounders`` on 20 seeded episodes of those ranges (its changed fraction against the
pretrained actor on its own states), beside the pretrained actor on the same episodes. A finished
run or evaluation is kept, a killed run resumes. Writes ``OUT/trained.json``: per form the score,
the paired difference to the actor with its 95% t-interval over episodes, and the changed fraction.
"""

from __future__ import annotations

import argparse
import sys
import time
from pathlib import Path

import numpy as np

from cfdata.base import jsonfile
from cftrain.evaluation.confounder_eval import episode_seeds

sys.path.insert(0, str(Path(__file__).parent))


class ZeroResidual:
    """A residual agent whose action is 0 on every step, as a policy."""

    def __init__(self, residual) -> None:
        self.residual = residual
        self.name = f"zero-residual ({residual.form})"

    @property
    def reference(self):
        return self.residual.base

    @property
    def hook(self):
        return self.residual.hook

    def act(self, obs: np.ndarray) -> np.ndarray:
        return self.residual.combine(obs, np.zeros(9, np.float32))


def check_task(task: str, episodes: int, seed: int) -> dict:
    from voi_map import SETTINGS

    from cfdata.sim.actors import PretrainedActor
    from cftrain.analysis.stats import summary
    from cftrain.common.agent import Residual
    from cftrain.common.manipulation import CHECK_EPISODES, TorqueWatch
    from cftrain.evaluation.confounder_eval import EpisodeWorld, run_episode

    s = SETTINGS[task]
    base = PretrainedActor(task)
    zero = TorqueWatch(ZeroResidual(Residual(base, 3.0, "torque")), base)
    actor, torque = [], []
    for index, protocol in enumerate(s.grid.protocols()):
        world = EpisodeWorld(protocol, task)
        try:
            seeds = episode_seeds(seed, index, episodes)
            for e in seeds:  # scores from unchecked episodes
                actor.append(run_episode(world, base, e, steps=s.horizon)["full_integrated"])
                torque.append(run_episode(world, zero.policy, e, s.horizon)["full_integrated"])
            for e in seeds[:CHECK_EPISODES]:  # the check in a pass of its own
                run_episode(world, zero, e, steps=s.horizon)
        finally:
            world.close()
    diff = np.array(torque) - np.array(actor)
    stats = summary(diff[None, :])
    return {
        "episodes": len(diff),
        "actor_mean": float(np.mean(actor)),
        "zero_torque_residual_mean": float(np.mean(torque)),
        "difference": float(diff.mean()),
        "ci95": stats["ci95"],
        "differ_share": float(np.mean(np.abs(diff) > 1e-4)),
        **{k: v for k, v in zero.summary().items() if not k.endswith("_per_episode")},
    }


RANGES = ("block_mass=0.015:0.4", "floor_friction=0.3:1.2")


def trained(args: argparse.Namespace) -> dict:
    """Train and evaluate a residual SAC in each form (skipping what is done); the summary."""
    import subprocess

    from scipy import stats

    from cfdata.sim.actors import PretrainedActor
    from cfdata.sim.ranges import parse_ranges
    from cftrain.evaluation.confounder_eval import ConfounderProtocol, evaluate_confounders

    bin_ = Path(sys.executable).parent
    protocol = f"in-range@{','.join(RANGES)}"
    ranges = [x for r in RANGES for x in ("--confounder-range", r)]
    steps = args.train_steps
    out: dict = {"steps": steps, "episodes": 20, "protocol": protocol}
    actor_path = args.out / "actor-in-range.json"
    if not actor_path.is_file():
        p = ConfounderProtocol("in-range", parse_ranges(",".join(RANGES)))
        found = evaluate_confounders(PretrainedActor("pushing"), (p,), 20, 0, "pushing", steps=300)
        jsonfile.write(actor_path, found)
    actor = np.array(
        [e["full_integrated"] for e in jsonfile.read(actor_path)["in-range"]["episodes"]]
    )
    out["actor"] = float(actor.mean())
    for form in ("substep", "torque", "target"):
        run = args.out / f"{form}-s0"
        if not (run / f"checkpoints/step-{steps:09d}/sac.zip").is_file():
            resume = ["--resume"] if (run / "config.json").is_file() else []
            train = [bin_ / "cftrain", "sac", "--variant", "intervene", "--rep-mode", "none"]
            train += ["--residual", "--residual-form", form, "--steps", steps, *ranges]
            train += ["--episode-steps", 300, "--checkpoint-every", 5000, "--seed", 0]
            subprocess.run([str(x) for x in [*train, "--out", run, *resume]], check=True)
        found = run / f"eval/step-{steps:09d}/confounder_scores.json"
        if not found.is_file():
            evaluate = [bin_ / "cftrain", "eval-confounders", run, "--protocols", protocol]
            subprocess.run([str(x) for x in [*evaluate, "--episodes", 20, "--resume"]], check=True)
        scores = jsonfile.read(found)
        entry = scores["protocols"]["in-range"]
        mine = np.array([e["full_integrated"] for e in entry["episodes"]])
        diff = mine - actor
        half = stats.t.ppf(0.975, len(diff) - 1) * diff.std(ddof=1) / np.sqrt(len(diff))
        out[form] = {
            "score": float(mine.mean()),
            "minus_actor": float(diff.mean()),
            "ci95": [float(diff.mean() - half), float(diff.mean() + half)],
            "changed_fraction": entry["changed_fraction"],
            "changed_range": [
                min(e["changed"] for e in entry["episodes"] if "changed" in e),
                max(e["changed"] for e in entry["episodes"] if "changed" in e),
            ],
            "inert": entry["inert"],
        }
        print(f"{form}: {out[form]}", flush=True)
    return out


def main() -> None:
    ap = argparse.ArgumentParser()
    ap.add_argument("--tasks", nargs="+", default=["pushing", "picking"])
    ap.add_argument("--episodes", type=int, default=10, help="paired episodes per cell")
    ap.add_argument("--seed", type=int, default=0)
    ap.add_argument("--out", type=Path, default=Path("runs/residual-check"))
    ap.add_argument("--trained", action="store_true", help="train and check each form's SAC")
    ap.add_argument("--train-steps", type=int, default=20_000)
    args = ap.parse_args()
    if args.trained:
        args.out.mkdir(parents=True, exist_ok=True)
        jsonfile.write(args.out / "trained.json", trained(args))
        return
    out: dict = {}
    t0 = time.perf_counter()
    for task in args.tasks:
        out[task] = check_task(task, args.episodes, args.seed)
        print(f"{task}: {out[task]} ({time.perf_counter() - t0:.0f} s)", flush=True)
    args.out.mkdir(parents=True, exist_ok=True)
    jsonfile.write(args.out / "residual-check.json", out)


if __name__ == "__main__":
    main()
