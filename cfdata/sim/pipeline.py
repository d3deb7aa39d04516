"""CausalWorld's evaluation pipeline with episodes that begin as a caller needs and steps that go
through the sub-step hook of the policy evaluated (:mod:`cfdata.sim.control`).

Both extension points are the pipeline's own: protocol objects (:func:`keeping_protocol` keeps
the interventions a protocol hands an episode at its start) and ``run_episode`` in a subclass
(:func:`episode_pipeline`). Interventions the pipeline's protocol wrapper applies after a step
are applied as before: the hooked step runs the robot first, then the wrapper's own ``step``.
"""

from __future__ import annotations

from collections.abc import Callable
from typing import Any

from cfdata.sim import control
from cfdata.sim.policy import Policy, check_of, hook_of
from cfdata.sim.world import evaluation_module

#: ``on_start(first_obs, env)``: called at every episode start with the pipeline's evaluation
#: environment, whose ``protocol.last`` holds the interventions of the episode's start.
OnStart = Callable[[Any, Any], None]


def _bases():
    evaluation = evaluation_module()
    # causal_world: importable only once evaluation_module() has set gym up
    from causal_world.evaluation.protocols.protocol import ProtocolBase

    return evaluation.EvaluationPipeline, ProtocolBase


def keeping_protocol(inner):
    """``inner`` (a benchmark protocol) that remembers its start-of-episode interventions
    (``last``)."""
    _, protocol_base = _bases()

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


def episode_pipeline(on_start: OnStart | None = None, adjusted: Policy | None = None, **kwargs):
    """An EvaluationPipeline (``kwargs`` are its own) whose episodes start with
    ``on_start(first_obs, env)`` and whose steps go through the hook and check of ``adjusted``
    (the policy the pipeline's ``policy_fn`` acts with; :func:`cfdata.sim.policy.hook_of`).
    The pipeline's own episode is otherwise untouched."""
    pipeline_base, _ = _bases()

    class EpisodePipeline(pipeline_base):
        def run_episode(self, policy_fn):
            obs = self.evaluation_env.reset()
            if on_start is not None:
                on_start(obs, self.evaluation_env)
            done = False
            while not done:
                action = policy_fn(obs)
                hook, check = hook_of(adjusted), check_of(adjusted)
                (obs, _, done, _), _ = control.step(self.evaluation_env, action, hook, check)
            return self.data_recorder.get_current_episode()

    kwargs["evaluation_protocols"] = [keeping_protocol(p) for p in kwargs["evaluation_protocols"]]
    return EpisodePipeline(**kwargs)
