"""One shard of a recording: its file-level header and its items, recorded in this process
(by a local worker process or a Ray task alike).

Item ``i`` always gets the same seed, whichever worker records it.
"""

from __future__ import annotations

import importlib.metadata as md
import json
import sys
from collections.abc import Callable
from pathlib import Path

from cfdata.data.interventions import Space
from cfdata.data.urdf import trifinger_urdf
from cfdata.datasets.remote import upload
from cfdata.format.codec import to_json
from cfdata.format.denormalise import Denormaliser
from cfdata.format.header import RecordingHeader
from cfdata.format.writer import RecordingWriter
from cfdata.recording.config import RecordConfig
from cfdata.recording.items import ItemGenerator
from cfdata.reports.card import descriptive_header
from cfdata.sim.actors import load_actor
from cfdata.sim.env import CausalWorldEnv
from cfdata.sim.policy import Policy

_VERSIONED = ("causalcf", "causal-world", "pybullet", "numpy", "torch", "mcap", "protobuf")


def shard_paths(cfg: RecordConfig) -> list[Path]:
    if cfg.workers == 1:
        return [cfg.out]
    stem = cfg.out.with_suffix("")
    return [Path(f"{stem}-{k + 1:02d}of{cfg.workers:02d}.mcap") for k in range(cfg.workers)]


def shard_items(count: int, workers: int, shard: int) -> range:
    return range(shard * count // workers, (shard + 1) * count // workers)


def _versions() -> dict[str, str]:
    out = {}
    for name in _VERSIONED:
        try:
            out[name] = md.version(name)
        except md.PackageNotFoundError:
            out[name] = "unknown"
    return out


def header(cfg: RecordConfig, env: CausalWorldEnv, shard: int) -> RecordingHeader:
    """The file-level metadata record: everything needed to interpret (and redo) the file."""
    low, high, normalised = env.observation_bounds()
    items = shard_items(cfg.count, cfg.workers, shard)
    spaces = {s.value: env.space_dict(s) for s in (Space.A, Space.B)}
    return RecordingHeader(
        task=cfg.task,
        mode=cfg.mode,
        config=cfg.to_json(),
        shard=shard,
        shards=cfg.workers,
        first_item=items.start,
        item_count=len(items),
        versions=_versions(),
        observation_layout=env.layout.to_json(),
        observation_names=tuple(env.layout.names()),
        observation_low=tuple(low.tolist()),
        observation_high=tuple(high.tolist()),
        observation_normalised=tuple(normalised.tolist()),
        action_dim=int(env.action_space.shape[0]),
        dt=float(env.dt),
        spaces=json.loads(to_json(spaces)),  # numpy values as plain JSON values
        confounder_ranges=tuple(str(r) for r in cfg.confounder_range),
        start_time_ns=int(round((cfg.start_time or 0.0) * 1e6)) * 1000,
        robot_urdf=trifinger_urdf(),
        **descriptive_header(cfg.task),
    )


def record_shard(
    cfg: RecordConfig,
    shard: int,
    progress: Callable[[int], None],
    actor: Policy | None = None,
) -> Path:
    """Record shard ``shard`` of ``cfg`` into its file; ``progress(1)`` after every item.

    ``actor`` replaces the one ``cfg.actor`` names (an agent being trained, in-process)."""
    # threadpoolctl: imported where used, not at start-up
    from threadpoolctl import threadpool_limits

    with threadpool_limits(1, user_api="blas"):  # one core per worker: no BLAS threads
        return _record_shard(cfg, shard, progress, actor)


def _record_shard(
    cfg: RecordConfig, shard: int, progress: Callable[[int], None], actor: Policy | None
) -> Path:
    env = CausalWorldEnv(
        cfg.task, space=cfg.intervene_space, seed=cfg.seed, ranges=cfg.confounder_range
    )
    actor = actor or load_actor(cfg.actor, cfg.task, cfg.seed, cfg.trust_pickle)
    torch = sys.modules.get("torch")  # loaded by an SB3 actor; the pretrained one is numpy
    if torch is not None:
        torch.set_num_threads(1)
    gen = ItemGenerator(cfg, env, actor)
    gen.check_targets()  # before any file is made
    path = shard_paths(cfg)[shard]
    low, high, normalised = env.observation_bounds()
    with RecordingWriter(path, header(cfg, env, shard), Denormaliser(low, high, normalised)) as w:
        for i in shard_items(cfg.count, cfg.workers, shard):
            item = gen.item(i)
            for k, ep in enumerate(item.episodes):
                w.write_episode(ep, item.links if k == len(item.episodes) - 1 else [])
            progress(1)
    env.close()
    if cfg.upload is not None:  # from the worker that wrote it, once it is complete
        upload(path, cfg.upload)
    return path
