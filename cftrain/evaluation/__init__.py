"""Evaluation on CausalWorld's protocols P0-P11 and on paired confounder protocols: scores
computed and returned (:mod:`~cftrain.evaluation.evaluate`), kept per protocol for resume,
written once (:mod:`~cftrain.evaluation.output`), on Ray when asked, and the privileged
evaluation twin (true confounders).

May import :mod:`cftrain.common` and below; not training.
"""
