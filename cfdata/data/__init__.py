"""The data model, without I/O: the observation layout (named once, with the world frame's
name), intervention targets, interventions and their events, tasks, the records a reader
returns (episodes, triplet links) and the TriFinger URDF and its kinematics.

May import :mod:`cfdata.base` only.
"""
