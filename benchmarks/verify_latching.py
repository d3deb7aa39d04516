"""Latching below CausalWorld's feasibility check, verified against CausalWorld's own path.

    python benchmarks/verify_latching.py                 # 200 items per mode, about 10 min
    python benchmarks/verify_latching.py --count 20      # a quick look

For every recording mode (counterfactual with sampled, sampled-all and canonical starts, paper,
plain with confounders and a goal per reset), the same config is recorded twice: with mass,
friction and goal latched unchecked (``CausalWorldEnv.unchecked``, the default) and with every
latch through ``set_starting_state`` (the reference). Each item is seeded on its own, so item k
is one seed; the two recordings must hold the same items (the same starts accepted and refused)
and every message must be equal, bit for bit (the start time, which a recording stamps from the
clock, is fixed). Prints one line per mode and the wall time of each path.
"""

from __future__ import annotations

import argparse
import tempfile
import time
from pathlib import Path

from mcap.reader import make_reader

from cfdata.data.interventions import Target
from cfdata.recording.config import Factual, RecordConfig, parse_confounders
from cfdata.recording.recorder import record
from cfdata.sim.env import CausalWorldEnv

MODES = {
    "counterfactual sampled": {"mode": "counterfactual", "factual": Factual.SAMPLED},
    "counterfactual sampled-all": {"mode": "counterfactual", "factual": Factual.SAMPLED_ALL},
    "counterfactual canonical": {"mode": "counterfactual", "factual": Factual.CANONICAL},
    "paper": {"mode": "paper"},
    "plain": {
        "mode": "plain",
        "confounders": parse_confounders("block_mass,floor_friction"),
        "intervene": Target.GOAL_POSE,
        "episode_steps": 40,
    },
}


def messages(path: Path) -> list[tuple[str, int, bytes]]:
    with open(path, "rb") as f:
        return [
            (channel.topic, message.log_time, message.data)
            for _, channel, message in make_reader(f).iter_messages()
        ]


def recorded(cfg: RecordConfig, unchecked: bool) -> tuple[list, float]:
    CausalWorldEnv.unchecked = unchecked
    t0 = time.perf_counter()
    (path,) = record(cfg, force=True)
    return messages(path), time.perf_counter() - t0


def main() -> None:
    ap = argparse.ArgumentParser()
    ap.add_argument("--count", type=int, default=200, help="items (seeds) per mode")
    ap.add_argument("--horizon", type=int, default=30)
    args = ap.parse_args()
    failed = []
    with tempfile.TemporaryDirectory() as tmp:
        for name, kw in MODES.items():
            cfg = RecordConfig(
                count=args.count,
                horizon=args.horizon,
                seed=3,
                start_time=1.8e9,
                out=Path(tmp) / "r.mcap",
                **kw,
            ).validate()
            fast, t_fast = recorded(cfg, True)
            slow, t_slow = recorded(cfg, False)
            same = fast == slow
            differing = sum(a != b for a, b in zip(fast, slow, strict=False))
            print(
                f"{name}: {len(fast)} messages, {'bit-identical' if same else 'DIFFER'} "
                f"({differing} differ, {abs(len(fast) - len(slow))} more or fewer); "
                f"unchecked {t_fast:.1f} s, reference {t_slow:.1f} s ({t_slow / t_fast:.2f}x)",
                flush=True,
            )
            if not same:
                failed.append(name)
    CausalWorldEnv.unchecked = True
    if failed:
        raise SystemExit(f"differ: {failed}")


if __name__ == "__main__":
    main()
