"""``cftrain sweep``: a grid of trials from a TOML file (:mod:`~cftrain.sweeps.config`), each
trained, evaluated and reported (:mod:`~cftrain.sweeps.trial`), one after another or as Ray
Tune trials (:mod:`~cftrain.sweeps.ray_tune`).

May import :mod:`cftrain.analysis` and below.
"""
