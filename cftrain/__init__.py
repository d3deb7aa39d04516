"""cftrain: SAC agents reading the causal representation, and their evaluation.

Layers, each importing only those below it (``pyproject.toml``'s contracts): ``cli``, then
:mod:`~cftrain.sweeps`, :mod:`~cftrain.analysis`, then :mod:`~cftrain.training` and
:mod:`~cftrain.evaluation` (these two independent of each other), then :mod:`~cftrain.common`.

stable-baselines3 probes for gym when it is imported; the modules that import it first import
gym quietly (:func:`cfdata.sim.world.import_gym_quietly`), so its banner never shows.
"""
