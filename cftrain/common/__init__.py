"""What training, evaluation and the analyses share (as SB3's ``common``): the typed configs, SB3
imported quietly, run folders, the agent's policy, the representation arms (online, shuffled,
oracle) and the shuffle pool, the gymnasium wrappers and environments, the knobs that adjust
the pretrained actor and the manipulation check of what they change.

May import :mod:`cfmodels` and :mod:`cfdata`; nothing else of cftrain.
"""
