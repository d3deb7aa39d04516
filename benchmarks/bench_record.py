"""Recording benchmarks (run by hand: python benchmarks/bench_record.py [--quick] [--task T]).

1. Recording overhead: `record` of plain episodes against bare stepping of the same
   environment with the same actor and the same reset interventions, each side building its
   environment. Target <= 1.05.
2. Counterfactual triplets: ms per default triplet recorded against a bare loop doing the same
   simulator work (target: within 5%), and against the stepping floor: the same environment
   stepped with the recorded actions, nothing else (target: within 1.3x), with where the time
   goes (``profile``: each part's ms per triplet, timed around its calls), and the same recording
   with every latch through CausalWorld's checked ``set_starting_state`` (the reference path).
3. Parallel recording: 2 workers against 1 on 2 cores. Target >= 1.7x.
"""

from __future__ import annotations

import argparse
import json
import sys
import tempfile
from pathlib import Path

import torch

sys.path.insert(0, str(Path(__file__).parent))
from common import (  # noqa: E402
    PLAIN_STEPS,
    bare_plain,
    bare_triplet,
    best_of,
    interleaved_best_of,
    plain_config,
    profile,
    seeded,
    stepping_floor,
)

from cfdata.data.tasks import TASK_NAMES  # noqa: E402
from cfdata.format.reader import open_recording  # noqa: E402
from cfdata.recording.config import RecordConfig  # noqa: E402
from cfdata.recording.recorder import record  # noqa: E402
from cfdata.recording.shard import record_shard  # noqa: E402
from cfdata.sim.actors import PretrainedActor  # noqa: E402
from cfdata.sim.env import CausalWorldEnv  # noqa: E402


def main() -> None:
    ap = argparse.ArgumentParser()
    ap.add_argument("--quick", action="store_true", help="smaller sizes (a smoke run)")
    ap.add_argument("--only", choices=["plain", "triplets", "parallel"], help="one part")
    ap.add_argument("--rounds", type=int, default=5, help="interleaved rounds (fastest of each)")
    ap.add_argument("--task", default="pushing", choices=TASK_NAMES, help="the task recorded")
    args = ap.parse_args()
    episodes, triplets, parallel = (2, 20, 40) if args.quick else (6, 100, 400)
    torch.set_num_threads(1)
    from threadpoolctl import threadpool_limits

    threadpool_limits(1, user_api="blas")  # as in every recording worker: both sides alike
    tmp = Path(tempfile.mkdtemp(prefix="cfdata-bench-"))
    task = args.task
    env, actor = CausalWorldEnv(task, seed=0), PretrainedActor(task)
    out: dict = {"task": task}

    if args.only in (None, "plain"):
        plain_overhead(env, actor, episodes, tmp, out, args.rounds)
    if args.only in (None, "triplets"):
        triplet_costs(env, actor, triplets, tmp, out, args.rounds)
    if args.only in (None, "parallel"):
        parallel_speedup(parallel, tmp, out, task)
    rounded = {k: v if isinstance(v, str) else round(v, 3) for k, v in out.items()}
    print(json.dumps(rounded, indent=2))


def plain_overhead(env, actor, episodes: int, tmp: Path, out: dict, rounds: int) -> None:
    """Both sides build their environment and step the same episodes (``record`` makes its
    own; so does a user's loop); ``own_env=False`` times the bare loop on a ready one, as
    before (the environment's construction, 50-90 ms, then counts against the recorder)."""
    task = env.task_name
    plain = plain_config(episodes, tmp / "plain.mcap", task)

    own, ready, rec = interleaved_best_of(
        lambda: bare_plain(None, actor, episodes, task),
        lambda: bare_plain(env, actor, episodes),
        lambda: record_shard(plain, 0, lambda n: None),
        repeats=rounds,
    )
    steps = episodes * PLAIN_STEPS
    out["bare_steps_per_s"] = steps / own
    out["record_steps_per_s"] = steps / rec
    out["record_overhead_ratio"] = rec / own
    out["record_overhead_ratio_ready_env"] = rec / ready


def triplet_costs(env, actor, triplets: int, tmp: Path, out: dict, rounds: int) -> None:
    cf = RecordConfig(task=env.task_name, count=triplets, out=tmp / "cf.mcap")
    record_shard(cf, 0, lambda n: None)  # the recording the floor steps through
    bare, rec, floor = interleaved_best_of(
        lambda: [bare_triplet(seeded(env), actor, 30) for _ in range(triplets)],
        lambda: record_shard(cf, 0, lambda n: None),
        lambda: stepping_floor(env, open_recording(cf.out)),
        repeats=rounds,
    )
    out["bare_ms_per_triplet"] = 1000 * bare / triplets
    out["record_ms_per_triplet"] = 1000 * rec / triplets
    out["triplet_ratio"] = rec / bare
    out["floor_ms_per_triplet"] = 1000 * floor / triplets
    out["triplet_floor_ratio"] = rec / floor
    CausalWorldEnv.unchecked = False  # every latch through CausalWorld's checked call
    reference = best_of(lambda: record_shard(cf, 0, lambda n: None))
    CausalWorldEnv.unchecked = True
    out["record_reference_ms_per_triplet"] = 1000 * reference / triplets
    out["reference_floor_ratio"] = reference / floor
    parts = profile(lambda: record_shard(cf, 0, lambda n: None))
    out.update({f"profile_{k}_ms_per_triplet": 1000 * v / triplets for k, v in parts.items()})


def parallel_speedup(parallel: int, tmp: Path, out: dict, task: str = "pushing") -> None:
    one = RecordConfig(task=task, count=parallel, out=tmp / "p1.mcap")
    two = RecordConfig(task=task, count=parallel, workers=2, out=tmp / "p2.mcap")
    t1 = best_of(lambda: record(one, force=True), 1)
    t2 = best_of(lambda: record(two, force=True), 1)
    out["triplets_per_s_1_worker"] = parallel / t1
    out["triplets_per_s_2_workers"] = parallel / t2
    out["parallel_speedup"] = t1 / t2


if __name__ == "__main__":
    main()
