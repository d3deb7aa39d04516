"""Evaluation that isolates the confounders: protocols that shift only block mass and friction,
with the same episode seeds (starts, goals, confounders) for every arm.

Each protocol is a set of confounder ranges (and an optional corner left out); episode ``k`` of
protocol ``p`` is seeded from ``(seed, p, k)`` alone, so every agent meets exactly the same
episodes and the differences between arms are paired. The score is CausalWorld's
full-integrated fractional success (the mean fractional success over the episode's steps: by
default a run's own training episode length, so that the evaluation never shows the agent inputs,
the time feature among them, outside the ranges it trained on).
"""

from __future__ import annotations

from pathlib import Path

from cfdata.base.errors import ConfigError
from cfdata.base.lock import output_lock
from cfdata.recording.config import EPISODE_STEPS
from cfdata.sim.actors import PretrainedActor
from cfdata.sim.policy import Policy
from cfdata.sim.ranges import ConfounderRange
from cftrain.common.episodes import EpisodeWorld, episode_seeds, run_episode
from cftrain.common.manipulation import CHECK_EPISODES, CHECK_KEYS, TorqueWatch
from cftrain.evaluation.evaluate import checkpoint_of, label_of, run_agent
from cftrain.evaluation.protocol_log import ProtocolLog
from cftrain.evaluation.protocols import ConfounderEvalConfig, ConfounderProtocol

__all__ = ["EpisodeWorld", "episode_seeds", "evaluate_confounders", "evaluate_run", "run_episode"]


def evaluate_protocol(
    agent: Policy,
    protocol: ConfounderProtocol,
    seeds: list[int],
    task: str,
    progress=None,
    steps: int = EPISODE_STEPS,
    reference: Policy | None = None,
) -> dict:
    """One protocol: its ranges and every episode's confounders and scores over ``steps``.
    With a ``reference`` (the unadjusted actor), the manipulation check in a pass of its own on
    the first :data:`cftrain.common.manipulation.CHECK_EPISODES` episodes (over every sub-step,
    on the agent's own states): each of them gets ``changed`` and ``torque_change``, the
    protocol ``changed_fraction``, ``torque_change`` and ``inert``."""
    world = EpisodeWorld(protocol, task)
    rows = []
    try:
        for s in seeds:
            rows.append(run_episode(world, agent, s, steps))
            if progress:
                progress(1)
        watch = None if reference is None else TorqueWatch(agent, reference)
        for row in rows[:CHECK_EPISODES] if watch is not None else ():
            run_episode(world, watch, row["seed"], steps)
            row["changed"] = round(watch.fractions()[-1], 4)
            row["torque_change"] = round(watch.magnitudes()[-1], 5)
    finally:
        world.close()
    out = {**protocol.to_json(), "episodes": rows}
    if watch is not None:
        out.update({k: v for k, v in watch.summary().items() if k in CHECK_KEYS})
    return out


def evaluate_confounders(
    agent: Policy,
    protocols: tuple[ConfounderProtocol, ...],
    episodes: int,
    seed: int = 0,
    task: str = "pushing",
    progress=None,
    steps: int = EPISODE_STEPS,
) -> dict:
    """Per protocol: its ranges and every episode's confounders and scores."""
    return {
        protocol.name: evaluate_protocol(
            agent, protocol, episode_seeds(seed, p, episodes), task, progress, steps
        )
        for p, protocol in enumerate(protocols)
    }


def beyond(protocol: ConfounderProtocol, trained: tuple[ConfounderRange, ...]) -> list[str]:
    """The confounders ``protocol`` draws outside the ``trained`` ranges (an oracle is shown
    them clipped to those ranges)."""
    known = {r.target: r for r in trained}
    return [
        str(r)
        for r in protocol.ranges
        if r.target in known and (r.low < known[r.target].low or r.high > known[r.target].high)
    ]


def evaluate_run(cfg: ConfounderEvalConfig, progress=None) -> Path:
    """Evaluate a run checkpoint's agent (as it trained, built afresh for every protocol so that
    no state crosses protocols) on ``cfg.protocols``, kept protocol by protocol
    (:mod:`cftrain.evaluation.protocol_log`); writes ``confounder_scores.json``. An oracle agent
    needs every ranged confounder of its run."""

    cfg = cfg.validate()
    train_cfg, path = checkpoint_of(cfg)
    names = {r.target for r in train_cfg.confounder_range}
    reads_truth = train_cfg.arm.needs_confounder_range
    for p in cfg.protocols:
        if reads_truth and {r.target for r in p.ranges} != names:
            raise ConfigError(
                f"protocol {p.name} varies other confounders than the {train_cfg.rep_mode} "
                "agent's run"
            )
    meta = {"label": label_of(train_cfg), "seed": cfg.seed, "run": str(cfg.run), "step": path.name}
    steps = cfg.steps or train_cfg.episode_steps
    identity = {
        **meta,
        "episodes": cfg.episodes,
        "steps": steps,
        "protocols": [{"name": p.name, **p.to_json()} for p in cfg.protocols],
    }
    out = cfg.out or cfg.run / "eval" / path.name
    with output_lock(out):
        log = ProtocolLog.open(out / "confounder_scores.json", identity, cfg.resume, cfg.force)
        if log.complete is not None:
            return log.final
        for p, protocol in enumerate(cfg.protocols):
            seeds = episode_seeds(cfg.seed, p, cfg.episodes)
            if protocol.name in log.done:
                if progress:
                    progress(len(seeds))
                continue
            agent, _ = run_agent(train_cfg, path, cfg.seed)
            reference = agent.reference or PretrainedActor(train_cfg.task)
            result = evaluate_protocol(
                agent, protocol, seeds, train_cfg.task, progress, steps, reference
            )
            if reads_truth:  # values beyond the training ranges were shown clipped to them
                result["oracle_clipped"] = beyond(protocol, train_cfg.confounder_range)
            log.save(protocol.name, result)
        log.finish(meta, [p.name for p in cfg.protocols])
    return log.final
