"""Re-simulating a recorded episode from its recorded start, interventions and actions."""

from __future__ import annotations

import numpy as np

from cfdata.data.interventions import Scope
from cfdata.data.records import Episode
from cfdata.sim.env import CausalWorldEnv


def resimulate(env: CausalWorldEnv, ep: Episode) -> np.ndarray:
    """Replay ``ep`` in ``env`` and return its observations (N+1, D).

    The start is the task's default state with the episode's accepted start-scope interventions
    latched in their recorded order; step-scope interventions are applied at their step.
    """
    accepted = [e for e in ep.interventions if e.accepted]
    start = [e.intervention for e in accepted if e.intervention.scope is Scope.START]
    at_step = {
        e.episode_step: e.intervention for e in accepted if e.intervention.scope is Scope.STEP
    }
    obs, _ = env.reset(options={"interventions": start})
    out = np.empty_like(ep.observations)
    out[0] = obs
    for i, action in enumerate(ep.actions):
        if i in at_step:
            env.intervene(at_step[i])
        out[i + 1], *_ = env.step(action)
    return out


def max_deviation(env: CausalWorldEnv, ep: Episode) -> float:
    """Largest absolute difference between the recorded and re-simulated observations."""
    return float(np.max(np.abs(resimulate(env, ep) - ep.observations)))
