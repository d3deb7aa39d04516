"""``cfdata record``: generate items in a process pool, one MCAP shard per worker.

Item ``i`` always gets the same seed, whichever worker records it, so the recorded triplets do
not depend on ``--workers``; only their split into shard files does.
"""

from __future__ import annotations

import hashlib
import multiprocessing as mp
import os
import queue as queue_module
import time
from collections.abc import Callable
from dataclasses import replace
from pathlib import Path

from cfdata.base.errors import CfdataError, ConfigError, OutputError
from cfdata.base.lock import output_lock
from cfdata.datasets.manifest import manifest_path, write_manifest
from cfdata.datasets.remote import check_destination, upload
from cfdata.format.reader import open_recording
from cfdata.format.writer import partial_path
from cfdata.recording.config import RecordConfig
from cfdata.recording.ray_backend import record_on_ray
from cfdata.recording.shard import record_shard, shard_items, shard_paths
from cfdata.sim.policy import Policy


def _worker(cfg: RecordConfig, shard: int, queue) -> None:
    try:
        record_shard(cfg, shard, lambda n: queue.put(("progress", n)))
        queue.put(("done", shard))
    except CfdataError as exc:
        queue.put(("error", str(exc)))
    except BaseException as exc:  # report instead of hanging the parent
        queue.put(("error", f"worker {shard} failed: {type(exc).__name__}: {exc}"))


def check_outputs(cfg: RecordConfig, force: bool) -> None:
    """Refuse to overwrite recordings unless ``force``; check the folder is writable."""
    outputs = shard_paths(cfg) + ([manifest_path(cfg.out)] if cfg.workers > 1 else [])
    for p in outputs:
        for path in (p, partial_path(p)):
            if path.is_dir():  # os.replace would fail on it at the very end
                raise OutputError(f"{path} is a folder, not a file: choose another --out")
        if p.exists() and not force:
            raise OutputError(f"{p} already exists (use --force to overwrite)")
        partial = partial_path(p)
        if p.suffix == ".mcap" and partial.exists() and not force:
            raise OutputError(
                f"{partial} holds an unrecovered recording: run `cfdata recover {partial}` "
                "first, or pass --force to discard it"
            )
    parent = cfg.out.parent
    try:
        parent.mkdir(parents=True, exist_ok=True)
    except OSError as exc:
        raise OutputError(f"cannot create {parent}: {exc.strerror}") from None
    if not os.access(parent, os.W_OK):
        raise OutputError(f"cannot write to {parent}")
    if cfg.upload is not None:
        check_destination(cfg.upload, [p.name for p in outputs], force)


def record(
    cfg: RecordConfig,
    *,
    actor: Policy | None = None,
    progress: Callable[[int], None] | None = None,
    force: bool = False,
) -> list[Path]:
    """Record ``cfg`` and return the shard paths (one file when ``cfg.workers == 1``).

    ``actor``: a policy of the caller's (an agent being trained) instead of the one
    ``cfg.actor`` names; it acts in this process, so it needs ``cfg.workers == 1``.
    ``progress(n)`` after every ``n`` finished items.
    """
    cfg.validate()
    if cfg.start_time is None:  # every shard's log times start from the same moment
        cfg = replace(cfg, start_time=round(time.time(), 6))
    progress = progress or (lambda n: None)
    if actor is not None and (cfg.workers != 1 or cfg.ray is not None):
        raise ConfigError("recording with a given actor runs in this process: use one worker")
    with output_lock(cfg.out):
        check_outputs(cfg, force)
        return _record(cfg, actor, progress)


def identical_episodes(paths: list[Path]) -> int:
    """How many episodes ``paths`` hold when there are two or more and all of them have the
    same observations bit for bit; 0 otherwise (read back one file at a time, stopping at the
    first that differs)."""

    first = None
    count = 0
    for path in paths:
        for ep in open_recording(path).episodes():
            obs = ep.observations
            digest = hashlib.blake2b(obs.tobytes() + repr(obs.shape).encode()).digest()
            if first is not None and digest != first:
                return 0
            first, count = digest, count + 1
    return count if count > 1 else 0


def identical_notice(cfg: RecordConfig, paths: list[Path]) -> str | None:
    """One line to show when every episode of the plain recording ``cfg`` wrote into ``paths``
    is the same (``cfdata record`` prints it on stderr); None otherwise, for the other modes
    (whose episodes always differ) and for shards not on this machine."""
    if (
        cfg.recording_mode.counts != "episodes"
        or cfg.count < 2
        or not all(p.is_file() for p in paths)
    ):
        return None
    n = identical_episodes(paths)
    if n == 0:
        return None
    why = (
        "every reset is the default start, with --intervene none, and the actor is "
        "deterministic; by default every reset draws a new goal"
        if cfg.do_target is None and not cfg.confounders
        else "their starts and actions give the same observations"
    )
    return f"cfdata: all {n} episodes are identical ({why})"


def _record(cfg: RecordConfig, actor: Policy | None, progress: Callable[[int], None]) -> list[Path]:
    if cfg.ray is not None:
        paths = record_on_ray(cfg, progress)
    elif cfg.workers == 1:
        return [record_shard(cfg, 0, progress, actor)]
    else:
        paths = _record_local(cfg, progress)
    if cfg.workers > 1:
        items = [shard_items(cfg.count, cfg.workers, k) for k in range(cfg.workers)]
        manifest = write_manifest(cfg.out, paths, items, cfg.to_json())
        if cfg.upload is not None:
            upload(manifest, cfg.upload)
    return paths


def _record_local(cfg: RecordConfig, progress: Callable[[int], None]) -> list[Path]:
    """Every shard in a process of its own."""
    ctx = mp.get_context("spawn")
    queue = ctx.Queue()
    procs = [
        ctx.Process(target=_worker, args=(cfg, k, queue), daemon=True) for k in range(cfg.workers)
    ]
    for p in procs:
        p.start()
    done = 0
    error = None
    try:
        while done < cfg.workers and error is None:
            try:
                kind, value = queue.get(timeout=1.0)
            except queue_module.Empty:
                dead = [p for p in procs if p.exitcode not in (None, 0)]
                if dead:  # killed without reporting (out of memory, a signal)
                    error = f"a recording worker died with exit code {dead[0].exitcode}"
                continue
            if kind == "progress":
                progress(value)
            elif kind == "done":
                done += 1
            else:
                error = value
    finally:
        if error is not None:
            for p in procs:
                p.terminate()
        for p in procs:
            p.join()
    if error is not None:
        raise CfdataError(error)
    return shard_paths(cfg)


__all__ = ["identical_notice", "record", "record_shard", "shard_paths"]
