"""A recorded triplet against the stepping floor in executed instructions (run by hand:
python benchmarks/count_triplets.py [--triplets N]).

The ``triplet_floor_ratio`` of ``bench_record.py --only triplets``, counted by valgrind's
callgrind instead of timed (as ``count_plain.py`` counts the plain overhead): on this shared
machine the timed floor has come out slower than the bare loop that does more work than it, so
a timed ratio moves by more than the margin it is read against. Three sides, each in its own
process under callgrind, once doing its workload once and once twice:

- ``record``: ``record_shard`` of the default counterfactual recording (building its
  environment, as in the timed benchmark);
- ``floor``: a ready environment stepped with every recorded episode's actions, each episode
  after a reset (the recording made beforehand);
- ``resets``: the same resets alone, taken from ``floor`` since the timed floor leaves them out.

The difference of the two processes is one warm workload. Six processes, two at a time: about
40 min on 2 cores with the default 100 triplets (as bench_record), 20 with 50. Instructions are
not seconds (the simulator's code and the interpreter's run at different instructions per
cycle): a repeatable stand-in for the timed ratio, not the same number. Not part of
``make bench``.
"""

from __future__ import annotations

import argparse
import json
import tempfile
from pathlib import Path

from callgrind import add_worker_options, is_worker, warm_counts

SIDES = ("record", "floor", "resets")


def work(side: str, triplets: int, times: int, folder: Path, source: Path) -> None:
    """Do ``side``'s workload ``times`` times (the process callgrind counts)."""
    import torch
    from threadpoolctl import threadpool_limits

    from cfdata.format.reader import open_recording
    from cfdata.recording.config import RecordConfig
    from cfdata.recording.shard import record_shard
    from cfdata.sim.env import CausalWorldEnv

    torch.set_num_threads(1)
    threadpool_limits(1, user_api="blas")
    if side != "record":
        env = CausalWorldEnv(seed=0)
        actions = [ep.actions for ep in open_recording(source).episodes()]
    for _ in range(times):
        if side == "record":
            record_shard(RecordConfig(count=triplets, out=folder / "cf.mcap"), 0, lambda n: None)
            continue
        for episode in actions:
            env.reset()
            if side == "floor":
                for a in episode:
                    env.step(a)


def main() -> None:
    ap = argparse.ArgumentParser()
    ap.add_argument(
        "--triplets",
        type=int,
        default=100,
        help="default triplets a workload (100, as bench_record)",
    )
    add_worker_options(ap, SIDES)
    args = ap.parse_args()
    if is_worker(ap, args):
        work(args.work, args.triplets, args.times, args.folder, args.source)
        return
    from cfdata.recording.config import RecordConfig
    from cfdata.recording.shard import record_shard

    with tempfile.TemporaryDirectory(prefix="cfdata-count-") as tmp:
        config = RecordConfig(count=args.triplets, out=Path(tmp) / "source.mcap")
        source = record_shard(config, 0, lambda n: None)
        extra = ["--triplets", str(args.triplets), "--source", str(source)]
        counts = warm_counts(SIDES, Path(tmp), extra, __file__, args.jobs)
    per = {side: n / args.triplets for side, n in counts.items()}
    floor = per["floor"] - per["resets"]
    out = {
        "record_instructions_per_triplet": per["record"],
        "floor_instructions_per_triplet": floor,
        "resets_instructions_per_triplet": per["resets"],
        "triplet_floor_ratio_instructions": per["record"] / floor,
        "with_resets_in_the_floor": per["record"] / per["floor"],
    }
    print(json.dumps({k: round(v, 4) for k, v in out.items()}, indent=2))


if __name__ == "__main__":
    main()
