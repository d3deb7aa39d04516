"""``counterfactual``: CoPhy triplets done right. A is a full rollout from a start with the
confounders latched; C is A's latched start plus the do-intervention, rolled out for T-1 steps
as D; the simulator is rewound to A's start between them."""

from __future__ import annotations

from cfdata.data.records import Role, TripletLink
from cfdata.data.targets import Target
from cfdata.recording.modes.base import ItemResult, RecordingMode


class Counterfactual(RecordingMode):
    name = "counterfactual"
    default_confounders = (Target.BLOCK_MASS, Target.FLOOR_FRICTION)
    same_start = True

    def item(self, gen, index: int, seed: int) -> ItemResult:
        # gymnasium (the simulator's adapter): imported where used, not at start-up
        from cfdata.sim.rollout import rollout

        cfg = gen.cfg
        env = gen.env
        conf = gen.confounders()
        obs_a = gen.sampled_reset(conf, list(cfg.factual.start_targets))
        initial = env.state_variables()
        snapshot = env.snapshot_start()
        values = gen.confounder_values(conf)
        fact = rollout(env, gen.actor, obs_a, cfg.horizon - 1)
        fact_ep = gen.episode(2 * index, Role.FACTUAL, seed, fact, index, values, initial)

        # C: A's latched start (its events are still in env.events) plus the do-intervention.
        obs_c = gen.latch_sampled(cfg.intervene)
        do_event = len(env.events) - 1  # the accepted do-intervention, after A's latched start
        cf_initial = env.state_variables()
        cf = rollout(env, gen.actor, obs_c, cfg.horizon - 1)
        cf_ep = gen.episode(2 * index + 1, Role.COUNTERFACTUAL, seed, cf, index, values, cf_initial)
        env.restore_start(snapshot)
        link = TripletLink(
            index=index,
            seed=seed,
            factual_episode=fact_ep.episode,
            ab_start=0,
            ab_length=len(fact.observations),
            counterfactual_episode=cf_ep.episode,
            c_index=0,
            d_length=len(cf.observations) - 1,
            intervention_target=env.events[do_event].intervention.label,
            confounders=values,
            intervention_event=do_event,
        )
        return ItemResult([fact_ep, cf_ep], [link])


MODE = Counterfactual()
