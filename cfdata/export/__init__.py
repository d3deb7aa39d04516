"""Export of recordings to other tools: Parquet tables with their card and statistics (base
install), and Minari datasets (the ``minari`` extra).

May import :mod:`cfdata.reports` and below; the Minari export also names the gymnasium
environments of :mod:`cfdata.sim.gym_envs`.
"""
