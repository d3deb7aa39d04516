"""The world the arms' tests share: pushing with mass and friction latched per episode over
wide ranges, a new goal at every reset, and an arm's vectors appended."""

from cfdata.data.layout import LAYOUT
from cfdata.sim.env import CausalWorldEnv
from cfdata.sim.ranges import parse_ranges
from cftrain.common.wrappers import AppendRepresentation, LatchedConfounders, NewGoalEveryReset

WIDE = parse_ranges("block_mass=0.015:0.4,floor_friction=0.3:1.2")
D = LAYOUT.dim


def world(rep=None, seed=0):
    """The world, with ``rep`` (an ``EpisodeRep``) appended when given."""
    env = LatchedConfounders(NewGoalEveryReset(CausalWorldEnv(seed=seed, ranges=WIDE)), WIDE)
    return AppendRepresentation(env, rep) if rep is not None else env
