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

from dataclasses import dataclass
from pathlib import Path

import numpy as np

from cfdata.base.errors import ConfigError
from cfdata.base.lock import output_lock
from cfdata.data.interventions import Space
from cfdata.recording.config import EPISODE_STEPS
from cfdata.recording.seeds import item_seed
from cfdata.sim.actors import PretrainedActor
from cfdata.sim.env import CausalWorldEnv
from cfdata.sim.policy import Policy
from cfdata.sim.ranges import ConfounderRange
from cfdata.sim.rollout import rollout
from cftrain.common.manipulation import CHECK_KEYS, TorqueWatch
from cftrain.common.wrappers import LatchedConfounders, NewGoalEveryReset
from cftrain.evaluation.evaluate import checkpoint_of, label_of, run_agent
from cftrain.evaluation.protocol_log import ProtocolLog
from cftrain.evaluation.protocols import ConfounderEvalConfig, ConfounderProtocol


@dataclass
class EpisodeWorld:
    """The world of a protocol: a goal from space A and the protocol's confounders per
    episode, seeded per episode."""

    protocol: ConfounderProtocol
    task: str = "pushing"

    def __post_init__(self) -> None:
        base = CausalWorldEnv(self.task, space=Space.A, seed=0, ranges=self.protocol.ranges)
        self.env = LatchedConfounders(
            NewGoalEveryReset(base, Space.A), self.protocol.ranges, self.protocol.excluded
        )

    def reset(self, seed: int):
        return self.env.reset(seed=seed)

    def close(self) -> None:
        self.env.close()


def episode_seeds(seed: int, protocol_index: int, episodes: int) -> list[int]:
    return [item_seed(seed, k, protocol_index, 7) for k in range(episodes)]


def run_episode(world: EpisodeWorld, agent: Policy, seed: int, steps: int = EPISODE_STEPS) -> dict:
    """One seeded episode; the agent is told where it starts (``begin``, with the true values
    for an oracle; ``start_episode`` for a privileged probe)."""
    obs, info = world.reset(seed)
    probe = getattr(agent, "episodes", None) is not None
    if not probe and hasattr(agent, "begin"):
        agent.begin(obs, info)
    r = rollout(world.env.unwrapped, agent, obs, steps, start=probe)
    return {
        "seed": seed,
        "confounders": {k: v[0] for k, v in info["confounders"].items()},
        "full_integrated": float(np.mean(r.fractional_success)),
        "last": float(r.fractional_success[-1]),
    }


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
    With a ``reference`` (the unadjusted actor), each episode's ``changed`` fraction and the
    protocol's ``changed_fraction``, ``torque_change`` and ``inert``
    (:mod:`cftrain.common.manipulation`, on the agent's own states, over every sub-step)."""
    world = EpisodeWorld(protocol, task)
    watch = TorqueWatch(agent, reference) if reference is not None else None
    rows = []
    for s in seeds:
        rows.append(run_episode(world, watch or agent, s, steps))
        if watch is not None:
            rows[-1]["changed"] = round(watch.fractions()[-1], 4)
            rows[-1]["torque_change"] = round(watch.magnitudes()[-1], 5)
        if progress:
            progress(1)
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
