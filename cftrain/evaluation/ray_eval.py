"""``cftrain eval --ray``: the protocols of an evaluation as Ray tasks (one CPU each, retried
when a worker or node dies). Every protocol is seeded on its own
(:func:`cftrain.evaluation.evaluate.protocol_seed`) and builds its agent afresh, so the scores equal
the local evaluation's for the same seed; each is kept by the driver as it arrives.
"""

from __future__ import annotations

from collections.abc import Callable

from cfdata.base.errors import CfdataError
from cfdata.recording.ray_backend import MAX_RETRIES, connect


def run_protocols(
    one: Callable[[str], dict],
    protocols: list[str],
    address: str,
    save: Callable[[str, dict], None],
    progress: Callable[[int], None] | None = None,
) -> None:
    """``save(name, one(name))`` for every protocol, each ``one(name)`` a Ray task."""
    # ray, google: imported where used, not at start-up
    import ray

    connect(address)
    task = ray.remote(num_cpus=1, max_retries=MAX_RETRIES)(one)
    pending = {task.remote(name): name for name in protocols}
    while pending:
        done, _ = ray.wait(list(pending), num_returns=1)
        for ref in done:
            name = pending.pop(ref)
            try:
                save(name, ray.get(ref))
            except ray.exceptions.RayTaskError as exc:
                cause = exc.cause if isinstance(exc.cause, CfdataError) else None
                raise CfdataError(
                    str(cause) if cause else f"protocol {name} failed: {exc}"
                ) from None
            if progress:
                progress(1)
