"""``cfdata validate``: integrity and invariants of a recording, optionally re-simulated."""

from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np
from mcap.reader import make_reader

from cfdata import schema
from cfdata.config import Mode
from cfdata.env import CausalWorldEnv
from cfdata.interventions import Target
from cfdata.layout import LAYOUT
from cfdata.reader import Recording
from cfdata.replay import max_deviation

#: Pushing couples block and goal size and re-centres both at z = h/2.
_SIZE_VARIABLES = (
    "goal_block.size",
    "goal_block.cartesian_position",
    "tool_block.size",
    "tool_block.cartesian_position",
)
#: Observation variables a do-intervention on each target may change in C.
INTERVENED_VARIABLES = {
    Target.GOAL_POSE: ("goal_block.cartesian_position", "goal_block.orientation"),
    Target.BLOCK_POSE: ("tool_block.cartesian_position", "tool_block.orientation"),
    Target.GOAL_SIZE: _SIZE_VARIABLES,
    Target.BLOCK_SIZE: _SIZE_VARIABLES,
}


@dataclass
class Report:
    path: str
    problems: list[str] = field(default_factory=list)
    checked: dict[str, int] = field(default_factory=dict)
    resimulated: int = 0
    max_deviation: float | None = None

    @property
    def ok(self) -> bool:
        return not self.problems


def _free_dims(target: Target) -> np.ndarray:
    mask = np.zeros(LAYOUT.dim, bool)
    for var in INTERVENED_VARIABLES.get(target, ()):
        mask[LAYOUT.slice(var)] = True
    return mask


def _check_episodes(rec: Recording, report: Report) -> None:
    n = 0
    for ep in rec.episodes():
        n += 1
        if ep.observations.shape != (len(ep) + 1, LAYOUT.dim):
            report.problems.append(f"episode {ep.episode}: observations {ep.observations.shape}")
        if not np.all(np.isfinite(ep.observations)):
            report.problems.append(f"episode {ep.episode}: non-finite observations")
        if len(ep.times) > 1 and not np.all(np.diff(ep.times) > 0):
            report.problems.append(f"episode {ep.episode}: times not increasing")
    report.checked["episodes"] = n


def _check_triplets(rec: Recording, report: Report) -> None:
    n = 0
    for t in rec.triplets():
        n += 1
        fact, cf = rec.episode(t.factual_episode), rec.episode(t.counterfactual_episode)
        if fact.confounders != cf.confounders or fact.confounders != t.confounders:
            report.problems.append(f"triplet {t.index}: confounders differ between its episodes")
        if t.intervention is None:
            report.problems.append(f"triplet {t.index}: no accepted do-intervention recorded")
            continue
        if len(t.d) != len(t.ab) - 1:
            report.problems.append(f"triplet {t.index}: |D| = {len(t.d)} but |AB| = {len(t.ab)}")
        if rec.mode == Mode.COUNTERFACTUAL.value:
            free = _free_dims(t.intervention.intervention.target)
            diff = np.abs(t.ab[0] - t.c)[~free].max()
            if diff > 0:
                report.problems.append(
                    f"triplet {t.index}: A and C differ by {diff:.3g} outside the intervened dims"
                )
    report.checked["triplets"] = n


def _check_steps(rec: Recording, report: Report) -> None:
    """The per-step messages agree with the episode blocks (finished files only)."""
    if not rec.indexed:
        return
    step_cls = schema.Step
    n, bad = 0, set()
    with open(rec.path, "rb") as f:
        for _, _channel, message in make_reader(f).iter_messages(topics=[schema.TOPIC_STEP]):
            msg = step_cls.FromString(message.data)
            ep = rec.episode(msg.episode)
            if not np.array_equal(
                np.asarray(msg.observation, np.float32), ep.observations[msg.index]
            ):
                bad.add(msg.episode)
            n += 1
    expected = sum(len(ep) + 1 for ep in rec.episodes())
    if n != expected:
        report.problems.append(f"{n} step messages for {expected} recorded observations")
    for e in sorted(bad):
        report.problems.append(f"episode {e}: step messages differ from its block")
    report.checked["steps"] = n


def validate(rec: Recording, resimulate: int = 0) -> Report:
    """Check ``rec``; with ``resimulate > 0`` replay that many episodes and measure deviations."""
    report = Report(str(rec.path))
    if not rec.complete:
        report.problems.append("recording is incomplete (writer did not finish)")
    _check_episodes(rec, report)
    _check_triplets(rec, report)
    _check_steps(rec, report)
    if resimulate > 0:
        episodes = list(rec.episodes())[:resimulate]
        space = rec.header_json("config").get("intervene_space", "A")
        env = CausalWorldEnv(rec.task, space=space, seed=0)
        devs = [max_deviation(env, ep) for ep in episodes]
        env.close()
        report.resimulated = len(devs)
        report.max_deviation = max(devs) if devs else 0.0
        if report.max_deviation != 0.0:
            report.problems.append(f"re-simulation deviates by up to {report.max_deviation:.3g}")
    return report
