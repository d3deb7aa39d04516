"""``constant``: the paper's single vector, the CF model's constant U (``causal_rep.npy``),
appended to every observation; causalcf-iter replaces it at every refit."""

from __future__ import annotations

from cftrain.common.representations.base import FixedVector


class Constant(FixedVector):
    name = "constant"

    def wrap(self, env, cfg, rep, pool):
        from cftrain.common.wrappers import RepresentationObservation  # gymnasium, off start-up

        return RepresentationObservation(env, rep.constant)


ARM = Constant()
