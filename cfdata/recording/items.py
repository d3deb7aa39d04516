"""One recording's items: each item index turns into finished episodes and triplet links, by the
recording mode's own code (:mod:`cfdata.recording.modes`), with the helpers here.

An item (a triplet, or a plain episode) is generated from its own seed, derived from the run seed
and the item index only, so the data does not depend on how items are split across workers.
"""

from __future__ import annotations

import numpy as np

from cfdata.base.errors import InterventionError, TargetNotInSpaceError
from cfdata.data.interventions import Intervention, Scope, Space, Target, bounds
from cfdata.data.records import Episode, Role
from cfdata.recording import modes
from cfdata.recording.config import RecordConfig
from cfdata.recording.modes.base import ItemResult
from cfdata.recording.seeds import item_seed
from cfdata.sim.actors import RandomActor
from cfdata.sim.env import CausalWorldEnv
from cfdata.sim.policy import Policy
from cfdata.sim.rollout import Rollout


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
        return modes.get(self.cfg.mode).item(self, index, seed)

    def check_targets(self) -> None:
        """Every target the recording draws has bounds in the task's spaces for each of its
        objects (:class:`~cfdata.base.errors.TargetNotInSpaceError` otherwise: stacking2's
        spaces do not vary block sizes), checked before anything is recorded."""
        cfg, env = self.cfg, self.env
        drawn = {t: cfg.space for t in cfg.confounders}
        for t in (*cfg.factual.start_targets, *([cfg.do_target] if cfg.do_target else [])):
            drawn[t] = cfg.intervene_space
        for target, space in drawn.items():
            sp = Space.RANGE if target in env.ranges else space
            for obj in env.objects(target):
                bounds(target, env.space_dict(sp), obj)

    # -- what the modes build with ------------------------------------------------------------
    def confounders(self) -> list[Intervention]:
        """Each confounder drawn for every object it can name (stacking2: each block's mass)."""
        env = self.env
        return [
            env.sample(t, self.cfg.space, obj=obj)
            for t in self.cfg.confounders
            for obj in env.objects(t)
        ]

    def one_object(self, target: Target) -> str | None:
        """The object a do-intervention on ``target`` changes: drawn with the item's generator
        where the task has several (stacking2's two blocks), else the one (None)."""
        objects = self.env.objects(target)
        return objects[0] if len(objects) == 1 else str(self.env.rng.choice(objects))

    def retry(self, attempt, what: str):
        """``attempt()`` until CausalWorld accepts it (each try draws anew), at most
        ``cfg.max_attempts`` times."""
        for _ in range(self.cfg.max_attempts):
            try:
                return attempt()
            except TargetNotInSpaceError:
                raise  # no draw can succeed
            except InterventionError:
                continue
        raise InterventionError(f"no feasible {what} in {self.cfg.max_attempts} draws")

    def sampled_reset(self, fixed: list[Intervention], targets: list[Target]) -> np.ndarray:
        """Reset with ``fixed`` latched plus fresh samples of ``targets``, resampling refusals."""

        def attempt() -> np.ndarray:
            space = self.cfg.intervene_space
            drawn = [self.env.sample(t, space, obj=o) for t in targets for o in self.env.objects(t)]
            return self.env.reset(options={"interventions": [*fixed, *drawn]})[0]

        return self.retry(attempt, ", ".join(targets))

    def latch_sampled(self, target: Target) -> np.ndarray:
        """Latch a draw of ``target`` (on :meth:`one_object`), resampling refusals."""
        env = self.env
        space = self.cfg.intervene_space
        return self.retry(
            lambda: env.latch(env.sample(target, space, obj=self.one_object(target))), target
        )

    def intervene_sampled(self, target: Target, step: int) -> np.ndarray:
        env = self.env
        space = self.cfg.intervene_space

        def attempt() -> np.ndarray:
            obj = self.one_object(target)
            return env.intervene(env.sample(target, space, scope=Scope.STEP, step=step, obj=obj))

        return self.retry(attempt, target)

    def episode(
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

    def confounder_values(self, ivs: list[Intervention]) -> dict[str, tuple[float, ...]]:
        return {iv.label: iv.value for iv in ivs}
