"""Per-episode representations inside CausalWorld's evaluation pipeline (``--rep-mode
probe-privileged``, and the arms that begin each episode: online, shuffled, oracle).

The pipeline gives no hook to probe and restart inside its episodes, so the probe runs in a twin
CausalWorld: every protocol keeps the interventions it hands the pipeline at an episode's start
(:func:`cfdata.sim.pipeline.keeping_protocol`); at the start of each episode the twin resets to
the same default start, applies the same interventions, and the pretrained actor probes it for
T-1 steps. The pipeline's own episode is untouched (:func:`cfdata.sim.pipeline.episode_pipeline`).
"""

from __future__ import annotations

import numpy as np

from cfdata.data.interventions import Space, Target
from cfdata.sim.actors import PretrainedActor
from cfdata.sim.env import present_value
from cfdata.sim.pipeline import episode_pipeline
from cfdata.sim.world import WorldSpec
from cftrain.common.agent import EpisodeEncoder


class EpisodeProbe:
    """Probes a twin of the evaluation world and infers U; ``policy`` then acts with it.

    ``encoder(window (T, D)) -> (R,)``; ``deviation``: the largest difference seen between the
    twin's start observation and the pipeline's (0 when the twin replicates it exactly).
    """

    def __init__(self, task: str, seed: int, encoder, horizon: int) -> None:
        self.twin = WorldSpec(task).build(Space.AB, seed)
        self.episodes = EpisodeEncoder(encoder, horizon, PretrainedActor(task))
        self.deviation = 0.0

    def infer(self, first_obs: np.ndarray, interventions: dict | None) -> np.ndarray:
        obs = self.twin.reset()
        if interventions:
            _, obs = self.twin.do_intervention(interventions)
        self.deviation = max(self.deviation, float(np.max(np.abs(obs - first_obs))))
        return self.episodes(np.asarray(obs, np.float32), self._step)

    def _step(self, action: np.ndarray) -> np.ndarray:
        return self.twin.step(action.astype(np.float64))[0]


def probing_pipeline(probe: EpisodeProbe, on_start, **kwargs):
    """An EvaluationPipeline whose episodes start with ``on_start(probe.infer(...))``
    (privileged: the twin is handed the protocol's true interventions)."""
    return episode_pipeline(
        lambda obs, env: on_start(probe.infer(obs, env.protocol.last)), **kwargs
    )


def true_confounders(env, names: list[str]) -> dict[str, tuple[float, ...]]:
    """PRIVILEGED: the evaluation world's own mass and friction, for an oracle agent: what
    pybullet holds (CausalWorld's stored copy may differ from it)."""
    return {n: present_value(env, Target(n)) for n in names}
