"""Ray benchmarks (run by hand: python benchmarks/bench_ray.py [--triplets N]).

1. Recording on a two-node Ray cluster (in-process, one CPU per node, 127.0.0.1, token
   authentication on) against the local two-worker pool, the same recording: triplets per
   second, ratio. Target >= 0.9.
2. The driver's ceiling: the progress counter's item updates per second (one call per recorded
   item, from two tasks at once), Ray tasks scheduled per second (one per shard), and manifest
   datasets indexed per second (`open_dataset` over the shards' summaries): how many triplets
   per second one driver can follow, and so how many nodes it could feed.
3. Bytes per triplet and the write bandwidth of one shard.
"""

from __future__ import annotations

import argparse
import json
import os
import sys
import tempfile
import time
from pathlib import Path

# before Ray is imported: keep every address on 127.0.0.1 (Ray otherwise swaps in the machine's)
os.environ["RAY_ENABLE_WINDOWS_OR_OSX_CLUSTER"] = "0"
os.environ.setdefault("RAY_USAGE_STATS_ENABLED", "0")
sys.path.insert(0, str(Path(__file__).parent))
from common import best_of  # noqa: E402

from cfdata.datasets.manifest import manifest_path
from cfdata.datasets.sources import open_dataset  # noqa: E402
from cfdata.recording.config import RecordConfig  # noqa: E402
from cfdata.recording.recorder import record  # noqa: E402


def cluster():
    import ray
    from ray.cluster_utils import Cluster

    c = Cluster(
        initialize_head=True,
        head_node_args={"num_cpus": 1, "include_dashboard": False, "node_ip_address": "127.0.0.1"},
    )
    c.add_node(num_cpus=1, node_ip_address="127.0.0.1")
    ray.init(address=c.address, log_to_driver=False)
    return c


def counter_rate(n: int) -> float:
    """Item updates per second the driver's progress counter absorbs (two senders)."""
    import ray

    from cfdata.recording.ray_backend import progress_counter

    counter = progress_counter()

    @ray.remote(num_cpus=1)
    def send(k: int) -> None:
        for _ in range(k):
            counter.add.remote(1)
        ray.get(counter.value.remote())

    t = time.perf_counter()
    ray.get([send.remote(n // 2) for _ in range(2)])
    while ray.get(counter.value.remote()) < n:
        time.sleep(0.001)
    rate = n / (time.perf_counter() - t)
    ray.kill(counter)
    return rate


def task_rate(n: int) -> float:
    """No-op tasks scheduled and collected per second by one driver."""
    import ray

    @ray.remote(num_cpus=1)
    def nothing() -> None:
        return None

    ray.get([nothing.remote() for _ in range(20)])  # warm the workers
    t = time.perf_counter()
    ray.get([nothing.remote() for _ in range(n)])
    return n / (time.perf_counter() - t)


def main() -> None:
    ap = argparse.ArgumentParser()
    ap.add_argument("--triplets", type=int, default=200)
    args = ap.parse_args()
    n = args.triplets
    tmp = Path(tempfile.mkdtemp(prefix="cfdata-bench-ray-"))
    out: dict[str, float] = {}
    local = RecordConfig(count=n, workers=2, seed=0, out=tmp / "local.mcap")
    t_local = best_of(lambda: record(local, force=True), 1)
    c = cluster()
    try:
        remote = RecordConfig(count=n, workers=2, seed=0, out=tmp / "ray.mcap", ray=c.address)
        record(RecordConfig(count=4, workers=2, out=tmp / "warm.mcap", ray=c.address))
        t_ray = best_of(lambda: record(remote, force=True), 1)
        out["local_pool_triplets_per_s"] = n / t_local
        out["ray_2_nodes_triplets_per_s"] = n / t_ray
        out["ray_over_local"] = t_local / t_ray
        out["driver_counter_items_per_s"] = counter_rate(20_000)
        out["driver_tasks_per_s"] = task_rate(500)
    finally:
        import ray

        ray.shutdown()
        c.shutdown()
    manifest = manifest_path(tmp / "ray.mcap")
    t_index = best_of(
        lambda: sum(len(r.triplet_links()) for r in open_dataset(manifest).recordings)
    )
    out["driver_index_triplets_per_s"] = n / t_index
    shards = sorted(tmp.glob("ray-*of*.mcap"))
    size = sum(p.stat().st_size for p in shards)
    out["bytes_per_triplet"] = size / n
    out["shard_write_mb_per_s"] = size / len(shards) / t_ray / 1e6
    print(json.dumps({k: round(v, 3) for k, v in out.items()}, indent=2))


if __name__ == "__main__":
    main()
