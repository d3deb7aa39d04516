"""``cfdata validate``: integrity and invariants of a recording, optionally re-simulated."""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import asdict, dataclass, field
from pathlib import Path

import numpy as np
from mcap.reader import make_reader

from cfdata.base.errors import ConfigError, InterventionError, RecordingError
from cfdata.data.interventions import TOWERS, Intervention, Target, current_value
from cfdata.data.layout import ObservationLayout
from cfdata.datasets.manifest import shard_problems
from cfdata.datasets.sources import expand_sources
from cfdata.format import schema
from cfdata.format.bounded import indexed_messages, open_bounded
from cfdata.format.integrity import check_file
from cfdata.format.reader import Recording, open_recording
from cfdata.recording import modes

#: Pushing couples block and goal size and re-centres both at z = h/2.
_SIZE_VARIABLES = (
    "goal_block.size",
    "goal_block.cartesian_position",
    "tool_block.size",
    "tool_block.cartesian_position",
)
#: The fields of its object a pose do-intervention may change in C.
_POSE_FIELDS = ("cartesian_position", "orientation")


def intervened_variables(iv: Intervention, layout: ObservationLayout) -> tuple[str, ...]:
    """Observation variables the do-intervention ``iv`` may change in C: its object's pose
    (each goal block's for stacking2's goal tower), or for a size pushing's coupled block and
    goal sizes and positions."""
    if iv.target in (Target.GOAL_SIZE, Target.BLOCK_SIZE):
        return _SIZE_VARIABLES
    if iv.target not in (Target.GOAL_POSE, Target.BLOCK_POSE):
        return ()
    name = iv.object_name
    prefixes = [b.prefix for b in layout.of_kind("goal")] if name in TOWERS else [name]
    return tuple(
        f"{p}.{f}" for p in prefixes for f in _POSE_FIELDS if f in layout.block(p).field_names()
    )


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

    def to_json(self) -> dict:
        return {**asdict(self), "ok": self.ok}

    def describe(self) -> str:
        """``PATH: ok (counts...)`` and one ``  - problem`` line per problem."""
        counts = ", ".join(f"{v} {k}" for k, v in self.checked.items())
        line = f"{self.path}: {'ok' if self.ok else 'FAILED'} ({counts}"
        if self.resimulated:
            line += f"; {self.resimulated} re-simulated, max deviation {self.max_deviation:.3g}"
        return "\n".join([line + ")", *(f"  - {p}" for p in self.problems)])


def _free_dims(iv: Intervention, layout: ObservationLayout) -> np.ndarray:
    mask = np.zeros(layout.dim, bool)
    for var in intervened_variables(iv, layout):
        mask[layout.slice(var)] = True
    return mask


def _check_episodes(rec: Recording, report: Report) -> None:
    n = 0
    for ep in rec.episodes():
        n += 1
        if ep.observations.shape != (len(ep) + 1, rec.layout.dim):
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
        fact = rec.episode(t.factual_episode)
        cf = rec.episode(t.counterfactual_episode)
        report.problems.extend(
            f"triplet {t.index}: {p}" for p in _confounder_problems(fact, cf, t.confounders)
        )
        if t.intervention is None:
            report.problems.append(f"triplet {t.index}: no accepted do-intervention recorded")
            continue
        if len(t.d) != len(t.ab) - 1:
            report.problems.append(f"triplet {t.index}: |D| = {len(t.d)} but |AB| = {len(t.ab)}")
        if rec.mode in modes.names() and modes.get(rec.mode).same_start:
            free = _free_dims(t.intervention.intervention, rec.layout)
            diff = np.abs(t.ab[0] - t.c)[~free].max()
            if diff > 0:
                report.problems.append(
                    f"triplet {t.index}: A and C differ by {diff:.3g} outside the intervened dims"
                )
            report.problems.extend(f"triplet {t.index}: {p}" for p in _do_problems(rec, t))
    report.checked["triplets"] = n


def _do_problems(rec: Recording, t) -> list[str]:
    """A same-start triplet's do-intervention as C's recorded simulator state holds it: its
    value there, and for a block's mass (never observed) every other block's mass as in A."""
    event = t.intervention
    iv = event.intervention
    a = rec.episode(t.factual_episode).initial_state
    c = rec.episode(t.counterfactual_episode).initial_state
    out = []
    held = _simulated(iv.label, c)
    if held is not None and not np.allclose(held, event.value_after, rtol=0, atol=1e-6):
        out.append(
            f"the do-intervention {iv.label} is {held} in C's start, recorded {event.value_after}"
        )
    if iv.target is Target.BLOCK_MASS:
        for block in rec.layout.of_kind("object"):
            if block.prefix == iv.object_name:
                continue
            name = f"{block.prefix}.{Target.BLOCK_MASS.value}"
            if _simulated(name, a) != _simulated(name, c):
                out.append(f"{name} differs between A and C; the do-intervention is on {iv.obj}")
    return out


def _simulated(name: str, state: dict) -> tuple[float, ...] | None:
    """The value of a confounder label (``block_mass``, ``tool_block_2.block_mass``) in a
    recorded simulator state."""
    obj, _, target = name.rpartition(".")
    try:
        return current_value(Target(target), state, obj or None)
    except (KeyError, ValueError, TypeError, InterventionError):
        return None


def _confounder_problems(fact, cf, labels: dict[str, tuple[float, ...]]) -> list[str]:
    """The simulator's own state at the start of A and of C (mass, friction, ...) must equal
    each other and the triplet's confounder labels."""
    out = []
    for name, label in labels.items():
        a = _simulated(name, fact.initial_state)
        c = _simulated(name, cf.initial_state)
        if a is None or c is None:
            out.append(f"{name} is missing from the simulator state recorded at the start")
        elif not np.allclose(a, c, rtol=0, atol=1e-9):
            out.append(f"{name} differs between the starts of A ({a}) and C ({c})")
        elif not np.allclose(a, label, rtol=0, atol=1e-6):
            out.append(f"{name} is {a} in the simulator but labelled {label}")
    return out


def _check_steps(rec: Recording, report: Report) -> None:
    """The per-step messages agree with the episode blocks (finished files only)."""
    if not rec.indexed:
        return
    step_cls = schema.StepMsg
    n = 0
    bad = set()
    with open_bounded(rec.path) as f:
        summary = make_reader(f).get_summary()
        steps = {c.id for c in summary.channels.values() if c.topic == schema.TOPIC_STEP}
        for message in indexed_messages(f, summary.chunk_indexes, steps):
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
    report.checked["observations"] = n  # one step message per observation: steps + episodes


def validate(rec: Recording, resimulate: int = 0, progress=None) -> Report:
    """Check ``rec``; with ``resimulate > 0`` replay that many episodes and measure deviations
    (``progress(1)`` after each)."""
    report = Report(str(rec.path))
    if not rec.complete:
        report.problems.append("recording is incomplete (writer did not finish)")
    damaged = check_file(rec.path) if rec.indexed else []
    report.problems.extend(f"checksum: {p}" for p in damaged)
    _check_episodes(rec, report)
    _check_triplets(rec, report)
    if not damaged:  # the per-step messages are read only from intact chunks
        try:
            _check_steps(rec, report)
        except Exception as exc:  # a chunk that parses but does not decode
            report.problems.append(f"step messages unreadable ({type(exc).__name__})")
    if resimulate > 0:
        # gymnasium: imported where used, not at start-up
        from cfdata.sim.env import CausalWorldEnv
        from cfdata.sim.ranges import ranges_of
        from cfdata.sim.replay import max_deviation

        episodes = list(rec.episodes())[:resimulate]
        space = rec.header.config.get("intervene_space", "A")
        env = CausalWorldEnv(rec.task, space=space, seed=0, ranges=ranges_of(rec.header))
        devs = []
        for ep in episodes:
            devs.append(max_deviation(env, ep))
            if progress:
                progress(1)
        env.close()
        report.resimulated = len(devs)
        report.max_deviation = max(devs) if devs else 0.0
        if report.max_deviation != 0.0:
            report.problems.append(f"re-simulation deviates by up to {report.max_deviation:.3g}")
    return report


def validate_files(
    files: list[Path],
    resimulate: int = 0,
    on_report: Callable[[Report], None] | None = None,
    progress: Callable[[int], None] | None = None,
) -> list[Report]:
    """:func:`validate` every file in turn; ``on_report`` sees each report as it is made,
    ``progress(1)`` follows every re-simulated episode. A shard a manifest names is checked
    against the size and SHA-256 the manifest gives (first, so that a shard that differs is
    reported even when it cannot be read)."""
    if resimulate < 0:
        raise ConfigError(f"--resimulate must be 0 or more, got {resimulate}")

    reports = []
    for f, manifest in expand_sources(files).items():
        reports.append(_validate_file(f, manifest, resimulate, progress))
        if on_report:
            on_report(reports[-1])
    return reports


def _validate_file(path: Path, manifest: Path | None, resimulate: int, progress) -> Report:

    differs = [f"manifest: {p}" for p in shard_problems(manifest, path)] if manifest else []
    try:
        report = validate(open_recording(path), resimulate, progress)
    except RecordingError as exc:
        if not differs:
            raise
        return Report(str(path), [*differs, f"unreadable: {exc}"])
    report.problems[:0] = differs
    return report
