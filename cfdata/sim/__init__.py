"""The simulator adapter: CausalWorld built in one place, its gymnasium environment, confounder
ranges, actors and the policy protocol, rollouts, replay and the loading of SB3 agents
(without pickle).

May import :mod:`cfdata.format`, :mod:`cfdata.data` and :mod:`cfdata.base`; not
:mod:`cfdata.recording`, export or viz.
"""
