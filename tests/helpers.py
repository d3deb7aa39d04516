"""Helpers shared by test modules (no test module imports another): tiny configs and records,
raw file contents, and headers damaged on purpose."""

from __future__ import annotations

import fcntl
from collections.abc import Callable, Mapping
from dataclasses import replace
from pathlib import Path

import numpy as np

from cfdata.data.interventions import Intervention, InterventionEvent, Scope, Space, Target
from cfdata.data.layout import LAYOUT
from cfdata.data.records import Episode, Role, TripletLink
from cfdata.recording.config import RecordConfig
from cfdata.recording.recorder import record


def episode(n: int = 3, index: int = 4) -> Episode:
    """A made-up counterfactual episode of ``n`` steps with a start and a step intervention."""
    rng = np.random.default_rng(index)
    iv = Intervention(Target.GOAL_POSE, (0.05, 1.0, 0.0325, 0.5), space=Space.A)
    step = Intervention(Target.BLOCK_MASS, (0.2,), scope=Scope.STEP, step=2, space=Space.B)
    return Episode(
        episode=index,
        role=Role.COUNTERFACTUAL,
        seed=2**62 + 5,
        task="pushing",
        actor="random",
        observations=rng.normal(size=(n + 1, 56)).astype(np.float32),
        actions=rng.uniform(-1, 1, (n, 9)).astype(np.float32),
        rewards=rng.normal(size=n),
        fractional_success=rng.uniform(size=n),
        times=np.arange(n + 1) * 0.012,
        triplet=2,
        confounders={"block_mass": (0.03,), "floor_friction": (0.5,)},
        world_params={"skip_frame": 3},
        task_params={"dense_reward_weights": [750.0, 250.0, 0.0]},
        initial_state={"tool_block": {"mass": 0.03}},
        interventions=(
            InterventionEvent(iv, (0.0, 0.0, 0.0325, 0.0), iv.value, True, 0, None),
            InterventionEvent(step, (0.03,), (0.03,), False, 2, (0.5,) * 56),
        ),
    )


def link() -> TripletLink:
    """The triplet link of :func:`episode`'s triplet."""
    return TripletLink(2, 9, 3, 0, 4, 4, 0, 3, "goal_pose", {"block_mass": (0.03,)}, 1)


def messages(path: Path) -> tuple[list[tuple[str, int, bytes]], list[bytes]]:
    """Every message of an MCAP file as (topic, log time, data), and its attachments' data."""
    from mcap.reader import make_reader

    with open(path, "rb") as f:
        reader = make_reader(f)
        msgs = [(c.topic, m.log_time, m.data) for _, c, m in reader.iter_messages()]
        blocks = [a.data for a in reader.iter_attachments()]
    return msgs, blocks


class RawHeader:
    """A header given as raw metadata, damaged as a test wants it: what the writer stores is
    :meth:`to_metadata` (the writer's own header, :class:`RecordingHeader`, refuses damage)."""

    def __init__(self, metadata: Mapping[str, str]) -> None:
        self.metadata = dict(metadata)
        self.robot_urdf = self.metadata.get("robot_urdf")
        start = self.metadata.get("start_time_ns", "0")
        self.start_time_ns = int(start) if start.isdigit() else 0
        self.layout = LAYOUT  # the scene's shapes: pushing's

    def to_metadata(self) -> dict[str, str]:
        return self.metadata


def tiny_sac():
    """SAC settings small enough for a test: learning after 50 steps, batches of 16."""
    from cftrain.common.config import SACConfig

    return replace(SACConfig(), learning_starts=50, batch_size=16, buffer_size=2000)


def tiny(variant, cf_model=None, **kw):
    """A 150-step training config with checkpoints every 50 steps."""
    from cftrain.common.config import TrainConfig

    base = dict(steps=150, checkpoint_every=50, sac=tiny_sac())
    return TrainConfig(variant=variant, cf_model=cf_model, **{**base, **kw})


#: Small but real: a few triplets with short horizons on the real CausalWorld.
TINY = dict(count=3, horizon=8, seed=7)


def make(tmp: Path, name: str, **kw) -> Path:
    cfg = RecordConfig(out=tmp / f"{name}.mcap", **{**TINY, **kw})
    return record(cfg)[0]


def once(path: Path, build: Callable[[], object]) -> Path:
    """``path``, made by ``build()`` unless an earlier call made it: once a run however many
    xdist workers ask (under a file lock in ``.once/`` beside it; its marker is written only
    when ``build`` returned, so a half-made ``path`` is never used)."""
    marks = path.parent / ".once"
    marks.mkdir(parents=True, exist_ok=True)
    with open(marks / f"{path.name}.lock", "w") as lock:
        fcntl.flock(lock, fcntl.LOCK_EX)
        done = marks / f"{path.name}.done"
        if not done.exists():
            build()
            done.touch()
    return path


def fit_model(files: list[Path], out: Path) -> Path:
    """A CF model folder fitted for one epoch (the default preset, tiny batches)."""
    from cfmodels.config import preset
    from cfmodels.fitting import fit

    cfg = preset("default", epochs=1, batch_size=4, val_fraction=0.25, holdout="none")
    return fit(files, cfg, out).out
