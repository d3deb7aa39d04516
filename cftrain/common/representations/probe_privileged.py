"""``probe-privileged`` (older name ``episode``): U from a probing rollout of the pretrained actor
for T-1 steps from each episode's start, after which the simulator is rewound to that start
(PRIVILEGED: a deployed agent cannot rewind the world). At evaluation a twin of the evaluation
world is handed the protocol's true interventions (:mod:`cftrain.common.probing`)."""

from __future__ import annotations

from cftrain.common.representations.base import FixedVector, Pipeline


class ProbePrivileged(FixedVector):
    name = "probe-privileged"
    privileged = True

    def wrap(self, env, cfg, rep, pool):
        # gymnasium, cfdata.sim: imported where used, not at start-up
        from cfdata.sim.actors import PretrainedActor
        from cftrain.common.wrappers import EpisodeRepresentation

        probe = PretrainedActor(cfg.task)
        return EpisodeRepresentation(env, rep.infer, rep.horizon, probe, rep.constant)

    def recording_encoder(self, cfg, rep):
        # cfdata.sim: imported where used, not at start-up
        from cfdata.sim.actors import PretrainedActor
        from cftrain.common.agent import EpisodeEncoder

        return EpisodeEncoder(rep.infer, rep.horizon, PretrainedActor(cfg.task))

    def pipeline(self, agent, rep, cfg, task, seed) -> Pipeline:
        from cftrain.common.probing import EpisodeProbe, probing_pipeline  # CausalWorld

        probe = EpisodeProbe(task, seed, rep.infer, rep.horizon)

        def make(**kwargs):
            return probing_pipeline(probe, lambda u: setattr(agent, "rep", u), **kwargs)

        return Pipeline(make, lambda: {"probe_start_deviation": probe.deviation})


ARM = ProbePrivileged()
