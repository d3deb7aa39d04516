"""cftrain: SAC agents reading the causal representation, and their evaluation.

stable-baselines3 probes for gym when it is imported; the modules that import it first import
gym quietly (:func:`cfdata.sim.world.import_gym_quietly`), so its banner never shows.
"""
