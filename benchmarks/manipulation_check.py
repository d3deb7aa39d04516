"""The manipulation check of the map's knob parts that have none (parts imported from an earlier
run by ``benchmarks/voi_map.py --import-episodes``), on the pretrained actor's states.

    python benchmarks/manipulation_check.py --tasks pushing    # about 3 min on one core

Per cell, the pretrained actor is rolled out on the map's seeded episodes (its own states, the
horizon of the map) once per knob value of every part without changed fractions, and at every
step the knob's torques are probed on the actor's state over every sub-step
(``cftrain.common.manipulation.TorqueWatch`` with ``on="reference"``: a strike knob counts the
steps from the episode's start). Each part gets ``changed`` (value -> per-episode fractions) and
``changed_on``; a part that has them is skipped, so a killed run resumes. The actor's scores on
these rollouts are checked against the part's reference scores (the same episodes, so the same
numbers; an imported reference holds them rounded to 4 decimals). The same states give the
changed fraction of each residual form (``cftrain.common.agent.Residual``) with a random agent,
r uniform in [-1, 1]^9 at the form's default alpha (``agents.json``): ``target``,
``clip(actor + 0.3 r, -1, 1)``, and ``torque``, ``alpha r`` (alpha 3) times the cap added to the
torque the controller asks for.
"""

from __future__ import annotations

import argparse
import sys
import time
from pathlib import Path

import numpy as np

from cfdata.base import jsonfile
from cftrain.common.knobs import is_actor
from cftrain.common.residual_forms import RESIDUAL_ALPHA, RESIDUAL_FORMS
from cftrain.evaluation.confounder_eval import episode_seeds

sys.path.insert(0, str(Path(__file__).parent))

ON = "the pretrained actor's states"


def on_actor_states(task: str, protocol, seeds: list[int], horizon: int, policies: dict):
    """The pretrained actor's scores on each seeded episode, and each policy's changed fractions
    against it on the actor's own states (name -> per-episode fractions)."""
    from cfdata.sim.actors import PretrainedActor
    from cftrain.common.manipulation import TorqueWatch
    from cftrain.evaluation.confounder_eval import EpisodeWorld, run_episode

    world, actor = EpisodeWorld(protocol, task), PretrainedActor(task)
    scores, changed = [], {}
    try:
        scores = [run_episode(world, actor, s, steps=horizon)["full_integrated"] for s in seeds]
        for name, policy in policies.items():
            watch = TorqueWatch(policy, actor, on="reference")
            for s in seeds:
                run_episode(world, watch, s, steps=horizon)
            changed[name] = watch.fractions()
    finally:
        world.close()
    return scores, changed


def check_cell(task: str, index: int, folder: Path, args: argparse.Namespace) -> list[str]:
    """Fill in every part of one cell folder that has no changed fractions."""
    from voi_map import SETTINGS, episodes, part_path, world_task

    from cfdata.sim.actors import PretrainedActor
    from cftrain.common.agent import RandomResidual
    from cftrain.common.knobs import KnobActor

    s = SETTINGS[task]
    protocol = s.grid.protocols()[index]
    todo = [k for k in s.knobs if "changed" not in _read(part_path(folder, task, protocol.name, k))]
    agents = part_path(folder, task, protocol.name, "agents")
    have = _current(_read(agents))
    if not todo and len(have) == len(RESIDUAL_FORMS):
        return []
    seeds = episode_seeds(args.seed, index, episodes(task, args.episodes, False))
    base = PretrainedActor(world_task(task))
    knobs = {
        (kind, f"{kind}={v:g}"): KnobActor(base, kind, v)
        for kind in todo
        for v in s.knobs[kind]
        if not is_actor(kind, v)
    }
    earlier = _current(_read(agents))
    randoms = [
        RandomResidual(base, RESIDUAL_ALPHA[form], seed=index, form=form) for form in RESIDUAL_FORMS
    ]
    new_randoms = {r.name: r for r in randoms if r.name not in earlier}
    policies = {name: k for (_, name), k in knobs.items()} | new_randoms
    scores, changed = on_actor_states(world_task(task), protocol, seeds, s.horizon, policies)
    reference = _read(part_path(folder, task, protocol.name, "reference"))
    # an imported reference holds its scores to 4 decimals
    if "scores" in reference and not np.allclose(
        reference["scores"]["pretrained"], scores, atol=5e-5
    ):
        raise SystemExit(f"{task}/{protocol.name}: the actor's rollouts differ from the reference")
    for kind in todo:
        path = part_path(folder, task, protocol.name, kind)
        part = _read(path)
        part["changed"] = {name: changed[name] for (k, name) in knobs if k == kind}
        part["changed_on"] = ON
        jsonfile.write(path, part)
    if new_randoms:  # each residual form, with a random agent
        merged = {r.name: earlier.get(r.name) or changed[r.name] for r in randoms}
        jsonfile.write(
            agents, {"changed": merged, "changed_on": ON, "seeds": seeds, "check": "substep"}
        )
        todo.append("agents")
    return todo


def _current(agents: dict) -> dict:
    """The random residuals' fractions of an agents file made by the check over every sub-step
    (an earlier file's, of the first sub-step alone, are measured again)."""
    return (agents.get("changed") or {}) if agents.get("check") == "substep" else {}


def _read(path: Path) -> dict:
    return jsonfile.read(path) if path.is_file() else {"changed": None}


def main() -> None:
    from voi_map import SETTINGS

    ap = argparse.ArgumentParser()
    ap.add_argument("--tasks", nargs="+", default=["pushing", "picking"])
    ap.add_argument("--episodes", type=int, default=None, help="default: the map's own")
    ap.add_argument("--seed", type=int, default=0)
    ap.add_argument("--out", type=Path, default=Path("runs/voi"))
    args = ap.parse_args()
    t0 = time.perf_counter()
    for task in args.tasks:
        for index, protocol in enumerate(SETTINGS[task].grid.protocols()):
            done = check_cell(task, index, args.out, args)
            print(
                f"{task}/{protocol.name}: {', '.join(done) or 'nothing to do'} "
                f"({time.perf_counter() - t0:.0f} s)",
                flush=True,
            )


if __name__ == "__main__":
    main()
