"""The CausalWorld tasks this toolkit supports and their settings (the paper's)."""

from __future__ import annotations

from dataclasses import dataclass

from cfdata.base.errors import ConfigError


@dataclass(frozen=True)
class TaskSpec:
    name: str
    dense_reward_weights: tuple[float, ...]
    pretrained_actor: str  # file name in causal_world/assets/baseline_actors


TASKS = {
    "pushing": TaskSpec("pushing", (750.0, 250.0, 0.0), "pushing_ppo_curr1.zip"),
    "picking": TaskSpec(
        "picking", (250.0, 0.0, 125.0, 0.0, 750.0, 0.0, 0.0, 0.005), "picking_ppo_curr1.zip"
    ),
}

#: The task names, for ``--task`` choices.
TASK_NAMES = tuple(TASKS)

#: skip_frame 3: dt = 0.012 s and 834 steps per 10 s episode.
SKIP_FRAME = 3


def task_spec(name: str) -> TaskSpec:
    try:
        return TASKS[name]
    except KeyError:
        raise ConfigError(f"unknown task {name!r}; known: {', '.join(TASKS)}") from None
