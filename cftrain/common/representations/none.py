"""``none``: the observation alone (intervene, no-intervene)."""

from __future__ import annotations

from cftrain.common.representations.base import AgentParts, FixedVector


class NoRepresentation(FixedVector):
    name = "none"
    needs_cf_model = False

    def wrap(self, env, cfg, rep, pool):
        return None

    def agent_parts(self, cfg, rep, seed, pool, constant) -> AgentParts:
        return AgentParts()


ARM = NoRepresentation()
