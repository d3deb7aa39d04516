"""The CausalWorld tasks this toolkit supports and their settings.

Every CausalWorld task that ships a pretrained actor (``causal_world/assets/baseline_actors``).
Dense reward weights: the paper's code's for pushing (CausalWorld's default with its third term
off) and picking (CausalWorld's default); CausalWorld's own defaults for reaching,
pick_and_place and stacking2, which the paper does not train on.
"""

from __future__ import annotations

from dataclasses import dataclass

from cfdata.base.errors import ConfigError
from cfdata.data.layout import ObservationLayout
from cfdata.data.targets import OBJECT_KIND, OBJECT_TARGETS, Target
from cfdata.data.task_layouts import layout_for


@dataclass(frozen=True)
class TaskSpec:
    name: str
    dense_reward_weights: tuple[float, ...]
    pretrained_actor: str  # file name in causal_world/assets/baseline_actors
    #: The object a goal intervention moves, where it is not the layout's goals: stacking2's
    #: ``goal_tower`` (both goal blocks, one on the other; CausalWorld has no pose of each).
    goal_object: str | None = None
    #: Where the dense reward weights come from.
    weights_from: str = "CausalWorld's default"

    @property
    def layout(self) -> ObservationLayout:
        """The task's structured observation, named (:mod:`cfdata.data.task_layouts`)."""
        return layout_for(self.name)

    def has_object_for(self, target: Target) -> bool:
        """Whether the task has an object ``target`` can change (a friction: always; reaching
        has no block)."""
        if target not in OBJECT_TARGETS:
            return True
        if OBJECT_KIND[target] == "goal" and self.goal_object is not None:
            return True
        return bool(self.layout.of_kind(OBJECT_KIND[target]))


TASKS = {
    "reaching": TaskSpec("reaching", (100000.0, 0.0, 0.0, 0.0), "reaching_ppo_curr1.zip"),
    "pushing": TaskSpec(
        "pushing", (750.0, 250.0, 0.0), "pushing_ppo_curr1.zip", weights_from="the paper's code"
    ),
    "picking": TaskSpec(
        "picking",
        (250.0, 0.0, 125.0, 0.0, 750.0, 0.0, 0.0, 0.005),
        "picking_ppo_curr1.zip",
        weights_from="the paper's code: CausalWorld's default",
    ),
    "pick_and_place": TaskSpec(
        "pick_and_place", (750.0, 50.0, 250.0, 0.0, 0.005), "pick_and_place_ppo_curr0.zip"
    ),
    "stacking2": TaskSpec(
        "stacking2", (750.0, 250.0, 250.0, 125.0, 0.005), "stacking2_ppo_curr1.zip", "goal_tower"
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
