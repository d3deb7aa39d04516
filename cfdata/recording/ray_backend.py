"""Recording on a Ray cluster: every shard of ``cfdata record --workers N`` runs as a Ray task
(one CPU, retried when a worker or a node dies), with the same item seeds as the local
processes, so the recorded content is the same whatever the backend and the number of nodes.

A task writes its shard under the shard's ``.partial`` name and renames it when complete: a
retried task starts its shard over and never leaves a duplicate. The shards must go to a
filesystem every node reaches (a local path on one machine, a shared mount on a cluster).

Ray's token authentication stays on; usage statistics are off. ``address``: ``local`` starts a
Ray instance in this process, ``auto`` joins the running cluster, ``HOST:PORT`` a given one.
"""

from __future__ import annotations

import logging
import os
import socket
import time
from collections.abc import Callable
from pathlib import Path

from cfdata.base.errors import CfdataError, ConfigError, OutputError
from cfdata.base.silence import quiet_fds
from cfdata.recording.config import RecordConfig

#: Retries of a shard whose worker or node died.
MAX_RETRIES = 3


def connect(address: str) -> None:
    """Join (or start, for ``local``) a Ray cluster; one line if it cannot be reached."""
    os.environ.setdefault("RAY_USAGE_STATS_ENABLED", "0")

    # ray, google: imported where used, not at start-up
    import ray

    if ray.is_initialized():
        return
    if address not in ("local", "auto"):
        _reachable(address)
    quiet = {"log_to_driver": False, "logging_level": logging.WARNING}
    try:
        with quiet_fds(2):  # Ray's C++ client logs a failed join itself
            if address == "local":
                ray.init(include_dashboard=False, **quiet)
            else:
                ray.init(address=address, **quiet)
    except (ConnectionError, RuntimeError, ValueError) as exc:
        first = str(exc).strip().splitlines()[0] if str(exc).strip() else type(exc).__name__
        if "InvalidAuthToken" in first:
            first = (
                "this machine lacks the cluster's authentication token (copy the output of "
                "`ray get-auth-token` on the head node to ~/.ray/auth_token, or to the file "
                "RAY_AUTH_TOKEN_PATH names)"
            )
        raise ConfigError(f"cannot join the Ray cluster at {address}: {first}") from None


def _reachable(address: str, timeout: float = 3.0) -> None:
    """A TCP connection to ``HOST:PORT`` opens (Ray itself retries an unreachable address for
    minutes)."""
    host, _, port = address.rpartition(":")
    try:
        with socket.create_connection((host, int(port)), timeout=timeout):
            pass
    except (OSError, ValueError) as exc:
        why = exc.strerror if isinstance(exc, OSError) and exc.strerror else str(exc)
        raise ConfigError(f"cannot join the Ray cluster at {address}: {why}") from None


def write_shard(cfg: RecordConfig, k: int, progress: Callable[[int], None]) -> str:
    """Record shard ``k`` where this worker runs; what fails there (a destination this node
    cannot write: on a cluster the path must be one every node reaches) is one line naming the
    node."""
    # mcap, google: imported where used, not at start-up
    from cfdata.recording.shard import record_shard, shard_paths

    node = socket.gethostname()
    try:
        return str(record_shard(cfg, k, progress))
    except CfdataError as exc:
        raise type(exc)(f"on node {node}: {exc}") from None
    except OSError as exc:
        why = exc.strerror or type(exc).__name__
        raise OutputError(f"on node {node}: cannot write {shard_paths(cfg)[k]}: {why}") from None


class Batched:
    """``progress(n)`` passed on at most once every ``period`` seconds, summed (and the rest by
    :meth:`flush`): a worker's progress costs the driver's counter a few calls a second, not one
    per item."""

    def __init__(self, send: Callable[[int], None], period: float = 0.25) -> None:
        self.send = send
        self.period = period
        self.pending = 0
        self.last = time.monotonic()

    def __call__(self, n: int) -> None:
        self.pending += n
        if time.monotonic() - self.last >= self.period:
            self.flush()

    def flush(self) -> None:
        if self.pending:
            self.send(self.pending)
        self.pending = 0
        self.last = time.monotonic()


def _shard_task():
    # ray, google: imported where used, not at start-up
    import ray

    @ray.remote(num_cpus=1, max_retries=MAX_RETRIES, retry_exceptions=False)
    def shard(cfg: RecordConfig, k: int, counter) -> str:
        progress = Batched(lambda n: counter.add.remote(n))
        try:
            return write_shard(cfg, k, progress)
        finally:
            progress.flush()

    return shard


def progress_counter():
    """A Ray actor the shards report their items to (``add.remote(n)``, ``value.remote()``),
    from which the driver's progress bar moves."""
    # ray, google: imported where used, not at start-up
    import ray

    @ray.remote(num_cpus=0)
    class Counter:
        def __init__(self) -> None:
            self.n = 0

        def add(self, n: int) -> None:
            self.n += n

        def value(self) -> int:
            return self.n

    # on the driver's node, which lives as long as the recording does
    here = ray.get_runtime_context().get_node_id()
    strategy = ray.util.scheduling_strategies.NodeAffinitySchedulingStrategy(here, soft=True)
    return Counter.options(scheduling_strategy=strategy).remote()


def record_on_ray(cfg: RecordConfig, progress: Callable[[int], None]) -> list[Path]:
    """Record every shard of ``cfg`` as a Ray task; ``progress(n)`` as items finish."""
    # ray, google: imported where used, not at start-up
    import ray

    # mcap, google: imported where used, not at start-up
    from cfdata.recording.shard import shard_paths

    connect(cfg.ray)
    counter = progress_counter()
    task = _shard_task()
    pending = [task.remote(cfg, k, counter) for k in range(cfg.workers)]
    shown = 0
    try:
        while pending:
            done, pending = ray.wait(pending, timeout=0.5)
            ray.get(done)  # raises what a task raised
            try:
                n = min(ray.get(counter.value.remote()), cfg.count)  # retried shards count again
            except ray.exceptions.RayActorError:  # the counter's node went: finish without it
                n = shown
            if n > shown:
                progress(n - shown)
                shown = n
    except ray.exceptions.RayTaskError as exc:
        cause = exc.cause if isinstance(exc.cause, CfdataError) else None
        raise CfdataError(str(cause) if cause else f"a recording task failed: {exc}") from None
    except ray.exceptions.RayError as exc:
        raise CfdataError(f"a recording task was lost: {type(exc).__name__}") from None
    finally:
        ray.kill(counter)
    if shown < cfg.count:
        progress(cfg.count - shown)
    return shard_paths(cfg)
