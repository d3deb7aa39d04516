"""The simulator adapter: CausalWorld built in one place, its gymnasium environment, confounder
ranges, actors and the policy protocol, rollouts, replay and the loading of SB3 agents
(without pickle).

May import :mod:`cfdata.format` and below; not :mod:`cfdata.recording`, export or viz.
"""
