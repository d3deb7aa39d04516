"""What is concluded from scores: intervals (:mod:`~cftrain.analysis.stats`), the robustness
report, the P-protocol report, the value-of-information map and its positive control (the
kick).

May import :mod:`cftrain.training`, :mod:`cftrain.evaluation` and below.
"""
