"""Recording overhead in executed instructions (run by hand: python benchmarks/count_plain.py).

The same two sides as ``bench_record.py --only plain`` (``record`` of plain episodes against
bare stepping, each building its environment), counted by valgrind's callgrind instead of
timed: on this shared machine the timed ratio moves by 10-20% between rounds, an instruction
count repeats (1.0674 twice for the same workload). A third side, ``writer``, is the recording
writer alone, rewriting the same plain episodes (read once from a recording made beforehand).

Each side runs in its own process under callgrind, once doing its workload once and once doing
it twice; the difference is one warm workload, with the imports and set-up cancelled. Six
processes, two at a time: about 35 min on 2 cores with 6 episodes, 16 min with 2 (valgrind:
Debian's ``valgrind`` package). Instructions are not seconds: the simulator's and the
interpreter's code run at different instructions per cycle, so the ratio is a repeatable
stand-in for the timed one, not the same number. Not part of ``make bench``.
"""

from __future__ import annotations

import argparse
import json
import tempfile
from pathlib import Path

from callgrind import add_worker_options, is_worker, warm_counts

SIDES = ("bare", "record", "writer")


def work(side: str, episodes: int, times: int, folder: Path, source: Path) -> None:
    """Do ``side``'s workload ``times`` times (the process callgrind counts)."""
    import torch
    from common import bare_plain, plain_config
    from threadpoolctl import threadpool_limits

    from cfdata.format.denormalise import Denormaliser
    from cfdata.format.reader import open_recording
    from cfdata.format.writer import RecordingWriter
    from cfdata.recording.shard import record_shard
    from cfdata.sim.actors import PretrainedActor

    torch.set_num_threads(1)
    threadpool_limits(1, user_api="blas")
    if side == "writer":
        src = open_recording(source)
        eps, denorm = list(src.episodes()), Denormaliser.from_header(src.header)
    actor = PretrainedActor("pushing") if side == "bare" else None
    for k in range(times):
        if side == "bare":
            bare_plain(None, actor, episodes)
        elif side == "record":
            record_shard(plain_config(episodes, folder / "plain.mcap"), 0, lambda n: None)
        else:
            with RecordingWriter(folder / f"copy{k}.mcap", src.header, denorm) as w:
                for ep in eps:
                    w.write_episode(ep)


def main() -> None:
    ap = argparse.ArgumentParser()
    ap.add_argument(
        "--episodes", type=int, default=6, help="plain episodes a workload (6, as bench_record)"
    )
    add_worker_options(ap, SIDES)
    args = ap.parse_args()
    if is_worker(ap, args):
        work(args.work, args.episodes, args.times, args.folder, args.source)
        return
    from common import PLAIN_STEPS, plain_config

    from cfdata.recording.shard import record_shard

    with tempfile.TemporaryDirectory(prefix="cfdata-count-") as tmp:
        source = record_shard(
            plain_config(args.episodes, Path(tmp) / "source.mcap"), 0, lambda n: None
        )
        extra = ["--episodes", str(args.episodes), "--source", str(source)]
        counts = warm_counts(SIDES, Path(tmp), extra, __file__, args.jobs)
    steps = args.episodes * PLAIN_STEPS
    per_step = {side: n / steps for side, n in counts.items()}
    out = {
        **{f"{side}_instructions_per_step": n for side, n in per_step.items()},
        "record_overhead_instructions": per_step["record"] / per_step["bare"],
        "writer_share_of_bare": per_step["writer"] / per_step["bare"],
    }
    print(json.dumps({k: round(v, 4) for k, v in out.items()}, indent=2))


if __name__ == "__main__":
    main()
