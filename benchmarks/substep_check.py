"""The manipulation check over every simulation sub-step, for the knobs and the residual forms in
their sub-step and earlier once-a-step forms, against what the first sub-step alone shows.

    python benchmarks/substep_check.py                      # pushing and picking, about 4 min
    python benchmarks/substep_check.py --episodes 2 --steps 100 --tasks pushing   # a minute

On seeded episodes of each task (mass 0.015-0.4 kg and friction 0.3-1.2 drawn per episode, a
goal from space A: ``cftrain eval-confounders``' world), every adjustment is compared with the
pretrained actor (``cftrain.common.manipulation.TorqueWatch``: at every step the world saved,
the other policy's torques probed on every sub-step, the world restored), on its own states and on
the actor's. Per adjustment and states: ``changed_fraction`` (the median over episodes of the
share of joint-sub-steps whose torque differs by more than 1% of the cap), ``torque_change`` (the
median of mean |dtau| / cap), and ``first_substep`` (the changed fraction on each step's first
sub-step alone: what a check of the first sub-step saw). Writes ``OUT/substep-check.json``; a task
already in it is skipped, so a killed run resumes.

    python benchmarks/substep_check.py --probe-cost         # seconds: what one probe costs

``--probe-cost``: the median over 5 interleaved rounds of 200 of a plain pushing step and of one
probe of the check (``cfdata.sim.control.probe_torques``: a pybullet ``saveState``, the step's 3
sub-steps, the restore), in ms, with their ratio.
"""

from __future__ import annotations

import argparse
import sys
import time
from pathlib import Path

import numpy as np

from cfdata.base import jsonfile

sys.path.insert(0, str(Path(__file__).parent))

RANGES = "block_mass=0.015:0.4,floor_friction=0.3:1.2"


def adjustments(task: str) -> dict:
    """name -> a fresh policy of every adjustment measured, over ``task``'s pretrained actor."""
    from residual_check import ZeroResidual

    from cfdata.sim.actors import PretrainedActor
    from cftrain.common.agent import RandomResidual, Residual
    from cftrain.common.knobs import KnobActor

    base = PretrainedActor(task)
    out = {
        "effort=0.75": KnobActor(base, "effort", 0.75),
        "effort@step=0.75": KnobActor(base, "effort", 0.75, form="step"),
        "random-residual=1 (substep)": RandomResidual(base, 1.0, form="substep"),
        "random-residual=3 (torque)": RandomResidual(base, 3.0, form="torque"),
        "zero-residual (substep)": ZeroResidual(Residual(base, 1.0, "substep")),
        "zero-residual (torque)": ZeroResidual(Residual(base, 3.0, "torque")),
    }
    if task == "picking":
        out["squeeze=1"] = KnobActor(base, "squeeze", 1.0)
        out["squeeze@step=1"] = KnobActor(base, "squeeze", 1.0, form="step")
    return out


def _first(episode: list) -> float:
    """The changed fraction of an episode's first sub-steps alone."""
    return float(np.mean(np.array(episode)[:, 0] > 0.01)) if episode else 0.0


def measure(task: str, episodes: int, steps: int, seed: int) -> dict:
    from cfdata.sim.actors import PretrainedActor
    from cfdata.sim.ranges import parse_ranges
    from cftrain.common.manipulation import TorqueWatch
    from cftrain.evaluation.confounder_eval import EpisodeWorld, episode_seeds, run_episode
    from cftrain.evaluation.protocols import ConfounderProtocol

    world = EpisodeWorld(ConfounderProtocol("in-range", parse_ranges(RANGES)), task)
    seeds = episode_seeds(seed, 0, episodes)
    out: dict = {}
    try:
        for on in ("own", "reference"):
            for name, policy in adjustments(task).items():
                if getattr(policy, "needs_robot", False):
                    policy.attach(world.env.unwrapped)
                watch = TorqueWatch(policy, PretrainedActor(task), on=on)
                for s in seeds:
                    run_episode(world, watch, s, steps=steps)
                first = [_first(e) for e in watch.records]
                summary = watch.summary()
                out.setdefault(name, {})[on] = {
                    "changed_fraction": round(summary["changed_fraction"], 4),
                    "torque_change": round(summary["torque_change"], 5),
                    "first_substep": round(float(np.median(first)), 4),
                }
                print(task, on, name, out[name][on], flush=True)
    finally:
        world.close()
    return {"episodes": episodes, "steps": steps, "seeds": seeds, "ranges": RANGES, **out}


def probe_cost(rounds: int = 5, n: int = 200) -> dict:
    from cfdata.sim.actors import PretrainedActor
    from cfdata.sim.control import probe_torques, raw_world
    from cfdata.sim.env import CausalWorldEnv

    env, actor = CausalWorldEnv("pushing", seed=0), PretrainedActor("pushing")
    obs, _ = env.reset(seed=1)
    step, probe = [], []
    try:
        for _ in range(rounds):
            t = time.perf_counter()
            for _ in range(n):
                obs = env.step(actor.act(obs))[0]
            step.append((time.perf_counter() - t) / n * 1e3)
            t = time.perf_counter()
            for _ in range(n):
                probe_torques(raw_world(env), actor.act(obs), None)
            probe.append((time.perf_counter() - t) / n * 1e3)
    finally:
        env.close()
    ratio = [p / s for p, s in zip(probe, step, strict=True)]
    return {
        "step_ms": round(float(np.median(step)), 3),
        "probe_ms": round(float(np.median(probe)), 3),
        "ratio": round(float(np.median(ratio)), 2),
        "ratio_range": [round(min(ratio), 2), round(max(ratio), 2)],
    }


def main() -> None:
    ap = argparse.ArgumentParser()
    ap.add_argument("--tasks", nargs="+", default=["pushing", "picking"])
    ap.add_argument("--episodes", type=int, default=4)
    ap.add_argument("--steps", type=int, default=300)
    ap.add_argument("--seed", type=int, default=0)
    ap.add_argument("--out", type=Path, default=Path("runs/substep-check"))
    ap.add_argument("--probe-cost", action="store_true", help="time one probe against a step")
    args = ap.parse_args()
    if args.probe_cost:
        print(probe_cost())
        return
    path = args.out / "substep-check.json"
    found = jsonfile.read(path) if path.is_file() else {}
    t0 = time.perf_counter()
    for task in args.tasks:
        if task in found:
            continue
        found[task] = measure(task, args.episodes, args.steps, args.seed)
        args.out.mkdir(parents=True, exist_ok=True)
        jsonfile.write(path, found)
        print(f"{task}: {time.perf_counter() - t0:.0f} s", flush=True)
    print(path)


if __name__ == "__main__":
    main()
