"""Per-episode representations inside CausalWorld's evaluation pipeline (``--rep-mode
probe-privileged``, and the arms that begin each episode: online, shuffled, oracle).

The pipeline gives no hook to probe and restart inside its episodes, so the probe runs in a twin
CausalWorld: every protocol is wrapped so that the interventions it hands the pipeline at an
episode's start are kept; at the start of each episode the twin resets to the same default
start, applies the same interventions, and the pretrained actor probes it for T-1 steps. The
pipeline's own episode is untouched. Both extension points are the pipeline's own: protocol
objects, and ``run_episode`` in a subclass.
"""

from __future__ import annotations

import numpy as np

from cfdata.data.interventions import Space, Target
from cfdata.sim.actors import PretrainedActor
from cfdata.sim.env import present_value
from cfdata.sim.world import WorldSpec, evaluation_module
from cftrain.common.agent import EpisodeEncoder


def _base():
    evaluation = evaluation_module()
    # causal_world: importable only once causal_world() has set gym up
    from causal_world.evaluation.protocols.protocol import ProtocolBase

    return evaluation.EvaluationPipeline, ProtocolBase


def keeping_protocol(inner):
    """``inner`` (a benchmark protocol) that remembers its start-of-episode interventions."""
    _, protocol_base = _base()

    class KeepingProtocol(protocol_base):
        def __init__(self) -> None:
            super().__init__(inner.get_name())
            self.inner = inner
            self.last: dict | None = None

        def init_protocol(self, env, tracker, fraction=1):
            self.inner.init_protocol(env=env, tracker=tracker, fraction=fraction)

        def get_num_episodes(self):
            return self.inner.get_num_episodes()

        def get_intervention(self, episode, timestep):
            interventions = self.inner.get_intervention(episode=episode, timestep=timestep)
            if timestep == 0:
                self.last = interventions
            return interventions

    return KeepingProtocol()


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


def episode_pipeline(on_start, **kwargs):
    """An EvaluationPipeline whose episodes start with ``on_start(first_obs, env)``: ``env`` is
    the pipeline's evaluation environment, whose ``protocol.last`` holds the interventions its
    protocol handed the episode. The pipeline's own episode is otherwise untouched."""
    pipeline_base, _ = _base()

    class EpisodePipeline(pipeline_base):
        def run_episode(self, policy_fn):
            obs = self.evaluation_env.reset()
            on_start(obs, self.evaluation_env)
            done = False
            while not done:
                obs, _, done, _ = self.evaluation_env.step(policy_fn(obs))
            return self.data_recorder.get_current_episode()

    kwargs["evaluation_protocols"] = [keeping_protocol(p) for p in kwargs["evaluation_protocols"]]
    return EpisodePipeline(**kwargs)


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
