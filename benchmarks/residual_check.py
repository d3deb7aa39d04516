"""The residual agent's forms at r = 0 (no learning): does the torque form start where the
pretrained actor is?

    python benchmarks/residual_check.py      # pushing and picking

On the map's grid cells (``benchmarks/voi_map.py``'s pushing and picking settings, their
horizons and seeded episodes), the pretrained actor and each residual form with a zero agent
(``cftrain.common.agent.Residual``, r = 0 on every step) are scored on the same episodes. The
``target`` form at r = 0 sends the actor's own action (its scores equal the actor's); the
``torque`` form holds the actor's joint error to two saturation errors, which leaves its torque on
the step's first sub-step as it was but can lower it on the step's later sub-steps. Writes
``OUT/residual-check.json``: per task the paired difference zero-torque-residual minus actor (mean,
95% interval over episodes, the share of episodes whose scores differ by more than 1e-4) and the
torque form's changed fraction at r = 0 on its own states.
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


class _Zero:
    """A residual agent whose action is 0 on every step, as a policy."""

    def __init__(self, residual) -> None:
        self.residual = residual
        self.name = f"zero-residual ({residual.form})"

    @property
    def reference(self):
        return self.residual.base

    def act(self, obs: np.ndarray) -> np.ndarray:
        return self.residual.combine(obs, np.zeros(9, np.float32))


def check_task(task: str, episodes: int, seed: int) -> dict:
    from voi_map import SETTINGS

    from cfdata.sim.actors import PretrainedActor
    from cftrain.analysis.stats import summary
    from cftrain.common.agent import Residual
    from cftrain.common.manipulation import TorqueWatch, check
    from cftrain.evaluation.confounder_eval import EpisodeWorld, run_episode

    s = SETTINGS[task]
    base = PretrainedActor(task)
    zero = TorqueWatch(_Zero(Residual(base, 3.0, "torque")), base)
    actor, torque = [], []
    for index, protocol in enumerate(s.grid.protocols()):
        world = EpisodeWorld(protocol, task)
        try:
            for e in episode_seeds(seed, index, episodes):
                actor.append(run_episode(world, base, e, steps=s.horizon)["full_integrated"])
                torque.append(run_episode(world, zero, e, steps=s.horizon)["full_integrated"])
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
        **{k: v for k, v in check(zero.fractions()).items() if k != "changed_per_episode"},
    }


def main() -> None:
    ap = argparse.ArgumentParser()
    ap.add_argument("--tasks", nargs="+", default=["pushing", "picking"])
    ap.add_argument("--episodes", type=int, default=10, help="paired episodes per cell")
    ap.add_argument("--seed", type=int, default=0)
    ap.add_argument("--out", type=Path, default=Path("runs/residual-check"))
    args = ap.parse_args()
    out: dict = {}
    t0 = time.perf_counter()
    for task in args.tasks:
        out[task] = check_task(task, args.episodes, args.seed)
        print(f"{task}: {out[task]} ({time.perf_counter() - t0:.0f} s)", flush=True)
    args.out.mkdir(parents=True, exist_ok=True)
    jsonfile.write(args.out / "residual-check.json", out)


if __name__ == "__main__":
    main()
