"""The toolkit's environments in gymnasium's registry, one per task: ``causalcf/Reaching-v0``,
``causalcf/Pushing-v0``, ``causalcf/Picking-v0``, ``causalcf/PickAndPlace-v0`` and
``causalcf/Stacking2-v0``, :class:`cfdata.sim.env.CausalWorldEnv` (built through cfdata's world
spec).

``gym.make("cfdata.sim.gym_envs:causalcf/Pushing-v0")`` imports this module, which registers them; a
Minari export names its environment by the same spec, so ``recover_environment()`` rebuilds it.
"""

from __future__ import annotations

import gymnasium as gym

from cfdata.data.tasks import TASK_NAMES

#: task -> environment id.
IDS = {
    task: "causalcf/" + "".join(part.capitalize() for part in task.split("_")) + "-v0"
    for task in TASK_NAMES
}
ENTRY_POINT = "cfdata.sim.env:CausalWorldEnv"


def register_envs() -> None:
    for task, env_id in IDS.items():
        if env_id not in gym.registry:
            gym.register(env_id, entry_point=ENTRY_POINT, kwargs={"task": task})


def env_spec(task: str) -> gym.envs.registration.EnvSpec:
    """The registered spec of ``task``'s environment."""
    register_envs()
    return gym.spec(IDS[task])


register_envs()
