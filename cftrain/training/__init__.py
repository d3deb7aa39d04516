"""Training SAC on the causal representation (``cftrain sac``): the loop
(:mod:`~cftrain.training.sac`), its callbacks and progress, exact resume, the CF model's refits
during training (``causalcf-iter``), the learning curve and the representation's loading.

May import :mod:`cftrain.common` and below; not evaluation.
"""
