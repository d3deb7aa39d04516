"""Reading benchmark (run by hand: python benchmarks/bench_read.py [--quick]).

Decoded steps per second from a recording: episodes as arrays through `open_recording`, and,
for comparison, decoding every per-step message with a generic MCAP reader. Target >= 100,000
steps/s for the former.
"""

from __future__ import annotations

import argparse
import json
import sys
import tempfile
from pathlib import Path

import torch
from mcap.reader import make_reader

sys.path.insert(0, str(Path(__file__).parent))
from common import best_of  # noqa: E402

from cfdata.format import schema  # noqa: E402
from cfdata.format.reader import open_recording  # noqa: E402
from cfdata.recording.config import NO_INTERVENTION, RecordConfig  # noqa: E402
from cfdata.recording.recorder import record  # noqa: E402


def main() -> None:
    ap = argparse.ArgumentParser()
    ap.add_argument("--quick", action="store_true")
    args = ap.parse_args()
    torch.set_num_threads(1)
    tmp = Path(tempfile.mkdtemp(prefix="cfdata-bench-"))
    n = 4 if args.quick else 24
    path = record(
        RecordConfig(
            mode="plain",
            count=n,
            confounders=(),
            intervene=NO_INTERVENTION,  # every episode from the default start
            workers=2,
            out=tmp / "plain.mcap",
        )
    )[0]
    rec = open_recording(path)
    steps = sum(len(e) + 1 for e in rec.episodes())

    def episodes():
        return [e.observations for e in open_recording(path).episodes()]

    def decode_step_messages():
        with open(path, "rb") as f:
            for _, _, m in make_reader(f).iter_messages(topics=[schema.TOPIC_STEP]):
                schema.StepMsg.FromString(m.data)

    t_blocks = best_of(episodes)
    t_msgs = best_of(decode_step_messages, 1)
    print(
        json.dumps(
            {
                "steps": steps,
                "file_mb": round(path.stat().st_size / 1e6, 2),
                "reader_steps_per_s": round(steps / t_blocks),
                "per_step_messages_steps_per_s": round(steps / t_msgs),
            },
            indent=2,
        )
    )


if __name__ == "__main__":
    main()
