"""``paper``: the reference code's data generation, one episode per triplet with a mid-episode
do-intervention."""

from __future__ import annotations

import numpy as np

from cfdata.base.errors import ConfigError
from cfdata.data.records import Role, TripletLink
from cfdata.data.targets import Target
from cfdata.data.tasks import task_spec
from cfdata.recording.modes.base import ItemResult, RecordingMode
from cfdata.recording.seeds import item_seed


class Paper(RecordingMode):
    name = "paper"

    def check(self, cfg) -> None:
        """Block mass is the only thing latched (per epoch); a range can name only it."""
        if any(r.target is not Target.BLOCK_MASS for r in cfg.confounder_range):
            raise ConfigError("paper mode latches block_mass only; a range can name only it")
        if not task_spec(cfg.task).layout.of_kind("object"):
            raise ConfigError(f"paper mode latches a block's mass; {cfg.task} has no block")

    def item(self, gen, index: int, seed: int) -> ItemResult:
        """The reference: AB = steps 1..T from the default start, a goal do-intervention at step T
        mid-episode gives C, D = the next T-1 steps. Block mass is latched once per epoch (the
        reference meant to; its per-epoch intervention was undone by the next reset)."""
        # gymnasium (the simulator's adapter): imported where used, not at start-up
        from cfdata.sim.rollout import rollout

        cfg = gen.cfg
        env = gen.env
        epoch_rng = np.random.default_rng(item_seed(cfg.seed, index // cfg.paper_epoch, 2))
        env.rng, item_rng = epoch_rng, env.rng
        # each block's mass, from its range when one is given
        blocks = env.objects(Target.BLOCK_MASS)
        masses = [env.sample(Target.BLOCK_MASS, cfg.space, obj=o) for o in blocks]
        env.rng = item_rng
        obs0, _ = env.reset(options={"interventions": masses})
        initial = env.state_variables()
        first = rollout(env, gen.actor, obs0, cfg.horizon)
        t = len(first.actions)
        obs_c = gen.intervene_sampled(cfg.intervene, t)
        do_event = len(env.events) - 1
        second = rollout(env, gen.actor, obs_c, cfg.horizon - 1, start=False)
        values = gen.confounder_values(masses)
        ep = gen.episode(index, Role.FACTUAL, seed, first.extend(second), index, values, initial)
        link = TripletLink(
            index=index,
            seed=seed,
            factual_episode=index,
            ab_start=1,
            ab_length=t,
            counterfactual_episode=index,
            c_index=t,
            d_length=len(second.actions),
            intervention_target=env.events[do_event].intervention.label,
            confounders=values,
            intervention_event=do_event,
        )
        return ItemResult([ep], [link])


MODE = Paper()
