"""The three recording modes. Each turns one item index into finished episodes and triplet links.

An item (a triplet, or a plain episode) is generated from its own seed, derived from the run seed
and the item index only, so the data does not depend on how items are split across workers.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from cfdata.base.errors import InterventionError
from cfdata.data.interventions import Intervention, Scope, Target
from cfdata.data.records import Episode, Role, TripletLink
from cfdata.recording.config import Factual, Mode, RecordConfig
from cfdata.sim.actors import RandomActor
from cfdata.sim.env import CausalWorldEnv
from cfdata.sim.policy import Policy
from cfdata.sim.rollout import Rollout, rollout


def item_seed(seed: int, index: int, *key: int) -> int:
    """A 63-bit seed for item ``index`` of a run seeded with ``seed``."""
    ss = np.random.SeedSequence(entropy=seed, spawn_key=(index, *key))
    return int(ss.generate_state(1, np.uint64)[0] >> np.uint64(1))


@dataclass
class ItemResult:
    episodes: list[Episode]
    links: list[TripletLink]


class ItemGenerator:
    """Generates the items (triplets or plain episodes) of one recording in one process."""

    def __init__(self, cfg: RecordConfig, env: CausalWorldEnv, actor: Policy) -> None:
        self.cfg = cfg
        self.env = env
        self.actor = actor

    def item(self, index: int) -> ItemResult:
        seed = item_seed(self.cfg.seed, index)
        self.env.rng = np.random.default_rng(seed)
        if isinstance(self.actor, RandomActor):
            self.actor.rng = np.random.default_rng(item_seed(self.cfg.seed, index, 1))
        return {
            Mode.COUNTERFACTUAL: self._counterfactual,
            Mode.PAPER: self._paper,
            Mode.PLAIN: self._plain,
        }[self.cfg.mode](index, seed)

    # -- helpers ------------------------------------------------------------------------------
    def _confounders(self) -> list[Intervention]:
        return [self.env.sample(t, self.cfg.space) for t in self.cfg.confounders]

    def _retry(self, attempt, what: str):
        """``attempt()`` until CausalWorld accepts it (each try draws anew), at most
        ``cfg.max_attempts`` times."""
        for _ in range(self.cfg.max_attempts):
            try:
                return attempt()
            except InterventionError:
                continue
        raise InterventionError(f"no feasible {what} in {self.cfg.max_attempts} draws")

    def _sampled_reset(self, fixed: list[Intervention], targets: list[Target]) -> np.ndarray:
        """Reset with ``fixed`` latched plus fresh samples of ``targets``, resampling refusals."""

        def attempt() -> np.ndarray:
            drawn = [self.env.sample(t, self.cfg.intervene_space) for t in targets]
            return self.env.reset(options={"interventions": [*fixed, *drawn]})[0]

        return self._retry(attempt, ", ".join(targets))

    def _latch_sampled(self, target: Target) -> np.ndarray:
        return self._retry(
            lambda: self.env.latch(self.env.sample(target, self.cfg.intervene_space)), target
        )

    def _intervene_sampled(self, target: Target, step: int) -> np.ndarray:
        space = self.cfg.intervene_space
        return self._retry(
            lambda: self.env.intervene(self.env.sample(target, space, scope=Scope.STEP, step=step)),
            target,
        )

    def _episode(
        self,
        index: int,
        role: Role,
        seed: int,
        r: Rollout,
        triplet: int,
        confounders: dict,
        initial: dict,
    ) -> Episode:
        return Episode(
            episode=index,
            role=role,
            seed=seed,
            task=self.cfg.task,
            actor=self.actor.name,
            observations=r.observations,
            actions=r.actions,
            rewards=r.rewards,
            fractional_success=r.fractional_success,
            times=np.arange(len(r.observations)) * self.env.dt,
            triplet=triplet,
            confounders=confounders,
            world_params=self.env.world_params(),
            task_params=self.env.task_params(),
            initial_state=initial,
            interventions=tuple(self.env.events),
        )

    def _confounder_values(self, ivs: list[Intervention]) -> dict[str, tuple[float, ...]]:
        return {iv.target.value: iv.value for iv in ivs}

    # -- modes --------------------------------------------------------------------------------
    def _counterfactual(self, index: int, seed: int) -> ItemResult:
        cfg = self.cfg
        env = self.env
        conf = self._confounders()
        start = {
            Factual.CANONICAL: [],
            Factual.SAMPLED: [Target.GOAL_POSE],
            Factual.SAMPLED_ALL: [Target.GOAL_POSE, Target.BLOCK_POSE],
        }[cfg.factual]
        obs_a = self._sampled_reset(conf, start)
        initial = env.state_variables()
        snapshot = env.snapshot_start()
        values = self._confounder_values(conf)
        fact = rollout(env, self.actor, obs_a, cfg.horizon - 1)
        fact_ep = self._episode(2 * index, Role.FACTUAL, seed, fact, index, values, initial)

        # C: A's latched start (its events are still in env.events) plus the do-intervention.
        obs_c = self._latch_sampled(cfg.intervene)
        do_event = len(env.events) - 1  # the accepted do-intervention, after A's latched start
        cf_initial = env.state_variables()
        cf = rollout(env, self.actor, obs_c, cfg.horizon - 1)
        cf_ep = self._episode(
            2 * index + 1, Role.COUNTERFACTUAL, seed, cf, index, values, cf_initial
        )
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
            intervention_target=cfg.intervene.value,
            confounders=values,
            intervention_event=do_event,
        )
        return ItemResult([fact_ep, cf_ep], [link])

    def _paper(self, index: int, seed: int) -> ItemResult:
        """The reference: AB = steps 1..T from the default start, a goal do-intervention at step T
        mid-episode gives C, D = the next T-1 steps. Block mass is latched once per epoch (the
        reference meant to; its per-epoch intervention was undone by the next reset)."""
        cfg = self.cfg
        env = self.env
        epoch_rng = np.random.default_rng(item_seed(cfg.seed, index // cfg.paper_epoch, 2))
        env.rng, item_rng = epoch_rng, env.rng
        mass = env.sample(Target.BLOCK_MASS, cfg.space)  # its range, when one is given
        env.rng = item_rng
        obs0, _ = env.reset(options={"interventions": [mass]})
        initial = env.state_variables()
        first = rollout(env, self.actor, obs0, cfg.horizon)
        t = len(first.actions)
        obs_c = self._intervene_sampled(cfg.intervene, t)
        do_event = len(env.events) - 1
        second = rollout(env, self.actor, obs_c, cfg.horizon - 1, start=False)
        values = self._confounder_values([mass])
        ep = self._episode(index, Role.FACTUAL, seed, first.extend(second), index, values, initial)
        link = TripletLink(
            index=index,
            seed=seed,
            factual_episode=index,
            ab_start=1,
            ab_length=t,
            counterfactual_episode=index,
            c_index=t,
            d_length=len(second.actions),
            intervention_target=cfg.intervene.value,
            confounders=values,
            intervention_event=do_event,
        )
        return ItemResult([ep], [link])

    def _plain(self, index: int, seed: int) -> ItemResult:
        """An ordinary episode from a start drawn with the item's generator: the confounders
        (``--space``) and, unless ``--intervene none``, the do-intervention (a new goal by
        default, from ``--intervene-space``) latched at reset, as the paper's training resets."""
        cfg = self.cfg
        env = self.env
        conf = self._confounders()
        targets = [] if cfg.do_target is None else [cfg.do_target]  # drawn with the item's seed
        obs0 = self._sampled_reset(conf, targets)
        initial = env.state_variables()
        r = rollout(env, self.actor, obs0, cfg.episode_steps)
        values = self._confounder_values(conf)
        return ItemResult([self._episode(index, Role.PLAIN, seed, r, -1, values, initial)], [])
