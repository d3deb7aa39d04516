"""``plain``: ordinary full episodes, a new goal at every reset by default (the paper's training
resets), no triplets."""

from __future__ import annotations

from cfdata.data.records import Role
from cfdata.recording.modes.base import ItemResult, RecordingMode


class Plain(RecordingMode):
    name = "plain"
    needs_do_intervention = False
    counts = "episodes"
    both_hint = "; in plain mode add --intervene none"

    def item(self, gen, index: int, seed: int) -> ItemResult:
        """An ordinary episode from a start drawn with the item's generator: the confounders
        (``--space``) and, unless ``--intervene none``, the do-intervention (a new goal by
        default, from ``--intervene-space``) latched at reset, as the paper's training resets."""
        # gymnasium (the simulator's adapter): imported where used, not at start-up
        from cfdata.sim.rollout import rollout

        cfg = gen.cfg
        env = gen.env
        conf = gen.confounders()
        targets = [] if cfg.do_target is None else [cfg.do_target]  # drawn with the item's seed
        obs0 = gen.sampled_reset(conf, targets)
        initial = env.state_variables()
        r = rollout(env, gen.actor, obs0, cfg.episode_steps)
        values = gen.confounder_values(conf)
        return ItemResult([gen.episode(index, Role.PLAIN, seed, r, -1, values, initial)], [])


MODE = Plain()
