"""CF-model training throughput (run by hand: python benchmarks/bench_fit.py [--quick]).

Training triplets per second of the vectorised model (batches, all time steps of the encoder at
once) against a batch-1, one-time-step-at-a-time loop of the same modules (the reference's
way), both on recorded default triplets (T = 30), one CPU thread, timed in interleaved rounds
(the best of each; the batch-1 loop over 32 triplets a round). Target: at least 20x. Also the
cost of loading the triplets: decoding the MCAP file against the memory-mapped cache.

``--objects``: instead, the default preset's training triplets per second on stacking2 (K = 2
blocks: two tokens, the interaction network over every pair, no fused one-object rollout)
against pushing (K = 1), the same number of recorded triplets each, in interleaved rounds.
"""

from __future__ import annotations

import argparse
import json
import sys
import tempfile
import time
from pathlib import Path

import torch

sys.path.insert(0, str(Path(__file__).parent))
import stepwise  # noqa: E402
from common import best_of, interleaved_best_rate  # noqa: E402

from cfdata.recording.config import RecordConfig  # noqa: E402
from cfdata.recording.recorder import record  # noqa: E402
from cfmodels import cache, dataset, fitting  # noqa: E402
from cfmodels.config import preset  # noqa: E402
from cfmodels.fitting import build  # noqa: E402


def _adam(params: list, lr: float) -> torch.optim.Adam:
    """The fit's own optimiser; plain Adam for a commit from before ``fitting.adam`` (a
    comparison against older code runs this file with that code on PYTHONPATH)."""
    if hasattr(fitting, "adam"):
        return fitting.adam(params, lr)
    return torch.optim.Adam(params, lr=lr)


def vectorised(cfg, data, batch: int) -> float:
    model, objective = build(cfg, data)
    opt = _adam([*model.parameters(), *objective.parameters()], cfg.lr)
    ab, c, d = (torch.as_tensor(a.copy()) for a in (data.ab, data.c, data.d))
    t = time.perf_counter()
    for idx in torch.arange(len(ab)).split(batch):
        opt.zero_grad()
        objective(model, ab[idx], c[idx], d[idx])[0].backward()
        opt.step()
    return len(ab) / (time.perf_counter() - t)


def per_step(cfg, data, count: int) -> float:
    """The paper's objective (MSE over D), one triplet per optimiser step."""
    model, _ = build(cfg, data)
    opt = torch.optim.Adam(model.parameters(), lr=cfg.lr)
    ab, c, d = (torch.as_tensor(a[:count].copy()) for a in (data.ab, data.c, data.d))
    t = time.perf_counter()
    for i in range(count):
        opt.zero_grad()
        torch.nn.functional.mse_loss(stepwise.forward(model, ab[i], c[i]), d[i]).backward()
        opt.step()
    return count / (time.perf_counter() - t)


def main() -> None:
    ap = argparse.ArgumentParser()
    ap.add_argument("--quick", action="store_true")
    ap.add_argument("--batch", type=int, default=64)
    ap.add_argument("--rounds", type=int, default=5, help="interleaved rounds (best of each)")
    ap.add_argument("--objects", action="store_true", help="stacking2 (K = 2) against pushing")
    args = ap.parse_args()
    torch.set_num_threads(1)
    tmp = Path(tempfile.mkdtemp(prefix="cfmodels-bench-"))
    n = 128 if args.quick else 512
    if args.objects:
        objects(tmp, n, args)
        return
    path = record(RecordConfig(count=n, workers=2, seed=0, out=tmp / "cf.mcap"))
    t = time.perf_counter()
    dataset.load(path, tmp / "cache")
    first_load = time.perf_counter() - t
    cached_load = best_of(lambda: dataset.load(path, tmp / "cache"))
    data = dataset.load(path, tmp / "cache")
    paper, default, count = preset("paper"), preset("default"), 16 if args.quick else 32
    slow, fast, fast_default = interleaved_best_rate(
        lambda: per_step(paper, data, count),
        lambda: vectorised(paper, data, args.batch),
        lambda: vectorised(default, data, args.batch),
        rounds=args.rounds,
    )
    print(
        json.dumps(
            {
                "triplets": len(data),
                "horizon": data.horizon,
                "load_first_s": round(first_load, 3),
                "load_cached_s": round(cached_load, 4),
                "cache_speedup": round(first_load / cached_load, 1),
                "per_step_batch1_triplets_per_s": round(slow, 1),
                f"vectorised_paper_batch{args.batch}_triplets_per_s": round(fast, 1),
                f"vectorised_default_batch{args.batch}_triplets_per_s": round(fast_default, 1),
                "speedup_paper": round(fast / slow, 1),
                "speedup_default": round(fast_default / slow, 1),
                "target_speedup": 20,
                "cache_entry_bytes": sum(p.stat().st_size for p in (tmp / "cache").glob("*")),
                "cache_version": cache.CACHE_VERSION,
            },
            indent=2,
        )
    )


def objects(tmp: Path, n: int, args) -> None:
    """Default-preset training triplets/s, stacking2 (K = 2) against pushing (K = 1)."""
    sets = {}
    for task in ("pushing", "stacking2"):
        cfg = RecordConfig(task=task, count=n, workers=2, seed=0, out=tmp / f"{task}.mcap")
        sets[task] = dataset.load(record(cfg), tmp / "cache")
    default = preset("default")
    one, two = interleaved_best_rate(
        lambda: vectorised(default, sets["pushing"], args.batch),
        lambda: vectorised(default, sets["stacking2"], args.batch),
        rounds=args.rounds,
    )
    out = {
        "triplets": n,
        "horizon": sets["pushing"].horizon,
        f"k1_pushing_batch{args.batch}_triplets_per_s": round(one, 1),
        f"k2_stacking2_batch{args.batch}_triplets_per_s": round(two, 1),
        "k2_over_k1": round(two / one, 3),
    }
    print(json.dumps(out, indent=2))


if __name__ == "__main__":
    main()
