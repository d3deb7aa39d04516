"""Value of information before any RL: does the best fixed adjustment of the pretrained actor
depend on the confounders?

A knob adjusts the actor without learning: ``gain g`` scales its joint-position error,
``a = clip(q + g * (pi(o) - q))`` with q the current joint positions (normalised like the
actions). For each bin of (mass, friction), every knob value is scored on the same seeded
episodes. The value of information is

    VoI = mean over bins of max_g S(bin, g)  -  max_g mean over bins of S(bin, g)

what knowing the bin is worth to the best knob; 0 means one setting is best everywhere. Picking
the best of noisy means biases that in-sample figure upwards (it is never below 0), so the figure
reported is cross-validated: the knobs are chosen on half of each bin's episodes and scored on the
other half, over many random halvings; it is near 0, or below, when there is no value.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from cfdata.actors import PretrainedActor
from cfdata.layout import LAYOUT
from cfdata.ranges import ConfounderRange
from cftrain.confounder_eval import ConfounderProtocol, EpisodeWorld, episode_seeds, run_episode
from cftrain.stats import summary

_Q = LAYOUT.slice("robot.joint_positions")


@dataclass
class GainActor:
    """The pretrained actor with its joint-position error scaled by ``gain``."""

    base: PretrainedActor
    gain: float
    name: str = "pretrained-gain"

    def act(self, obs: np.ndarray) -> np.ndarray:
        q = obs[_Q]
        return np.clip(q + self.gain * (self.base.act(obs) - q), -1.0, 1.0).astype(np.float32)


def bins(mass: list[float], friction: list[float]) -> list[ConfounderProtocol]:
    """Protocols over the grid cells of the given bin edges."""
    out = []
    for m0, m1 in zip(mass, mass[1:], strict=False):
        for f0, f1 in zip(friction, friction[1:], strict=False):
            ranges = (
                ConfounderRange("block_mass", m0, m1),
                ConfounderRange("floor_friction", f0, f1),
            )
            out.append(ConfounderProtocol(f"m{m0:g}-{m1:g}/f{f0:g}-{f1:g}", ranges))
    return out


def value_of_information(
    task: str, protocols: list[ConfounderProtocol], gains: list[float], episodes: int, seed: int
) -> dict:
    """Scores (bins, gains, episodes), the best gain per bin, the VoI and its bootstrap CI."""
    base = PretrainedActor(task)
    scores = np.zeros((len(protocols), len(gains), episodes))
    for b, protocol in enumerate(protocols):
        world = EpisodeWorld(protocol, task)
        for k, s in enumerate(episode_seeds(seed, b, episodes)):
            for g, gain in enumerate(gains):
                scores[b, g, k] = run_episode(world, GainActor(base, gain), s)["full_integrated"]
        world.close()
    means = scores.mean(axis=2)
    best_global = int(means.mean(axis=0).argmax())
    per_bin = means.max(axis=1)
    rng = np.random.default_rng(seed)
    cv = np.array([_cross_validated(scores, rng) for _ in range(500)])
    return {
        "task": task,
        "gains": gains,
        "bins": [p.name for p in protocols],
        "scores": means.tolist(),
        "best_gain_per_bin": [gains[i] for i in means.argmax(axis=1)],
        "best_global_gain": gains[best_global],
        "voi_in_sample": float(per_bin.mean() - means.mean(axis=0).max()),
        "voi": float(cv.mean()),
        "voi_ci95": [float(np.percentile(cv, 2.5)), float(np.percentile(cv, 97.5))],
        "gain_1": summary(scores[:, gains.index(1.0)] if 1.0 in gains else scores[:, 0]),
        "episodes": episodes,
    }


def _cross_validated(scores: np.ndarray, rng: np.random.Generator) -> float:
    """One random halving of the episodes: knobs chosen on one half, scored on the other."""
    order = rng.permutation(scores.shape[2])
    half = len(order) // 2
    pick, test = scores[:, :, order[:half]].mean(axis=2), scores[:, :, order[half:]].mean(axis=2)
    rows = np.arange(len(scores))
    per_bin = test[rows, pick.argmax(axis=1)].mean()
    return float(per_bin - test[:, pick.mean(axis=0).argmax()].mean())
