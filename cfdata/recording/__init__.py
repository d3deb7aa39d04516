"""Recording: the typed record config, the recording modes (counterfactual, paper, plain), the
recorder that writes shards, the Ray backend and validation of a recording against a replay.

May import :mod:`cfdata.sim`, :mod:`cfdata.reports` and below. A new recording mode is one
module of :mod:`cfdata.recording.modes`.
"""
