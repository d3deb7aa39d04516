"""The positive control of the value-of-information map: a setting built to have value.

A **kick**: the fingers are raised out of the way (CausalWorld's own raised pose) and held
there; the block rests at the arena's centre, axis-aligned, and the goal lies :data:`DISTANCE`
ahead of it along one of the four axis directions (drawn per episode); on the first step the
block is given a speed ``v`` toward the goal. The knob is ``v``. The block slides
``v^2 / (2 mu g)`` on a floor of friction ``mu`` (its own friction is 1 and pybullet multiplies
the two), so the best ``v`` is about ``sqrt(2 mu g D)``: it moves with friction, and knowing the
friction is worth something. The VoI map's code and statistics (:mod:`cftrain.analysis.voi`) must
find that value here; if they do not, the instrument is wrong.

**Privileged**: the kick sets the block's velocity in the simulator directly
(:meth:`cfdata.sim.env.CausalWorldEnv.set_object_velocity`, in every physics client CausalWorld
keeps), no actuator involved, at most CausalWorld's own bound on the block's linear velocity
(``tool_block_linear_velocity``); the fingers are placed in CausalWorld's raised pose
(:meth:`cfdata.sim.env.CausalWorldEnv.raise_fingers`). The episode is then the shared rollout
(:func:`cfdata.sim.rollout.rollout`) of the do-nothing floor.

Each episode is scored as the map scores one (full-integrated fractional success over the
horizon). The manipulation check of a kick is the block's speed read back from pybullet right
after it: changed when it differs from the unkicked block's (0) by more than
:data:`cftrain.common.manipulation.TOLERANCE` of the speed bound.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from cfdata.data.interventions import Intervention, Space, Target
from cfdata.sim.rollout import rollout
from cftrain.analysis.voi import cross_validated, knob_voi, shuffled_cells
from cftrain.common.knobs import HoldStill
from cftrain.common.manipulation import TOLERANCE
from cftrain.evaluation.protocols import ConfounderProtocol

#: Metres from the block's centre to the goal's (less than the block's 0.065 m edge, so the
#: unkicked block already overlaps the goal in part; CausalWorld's speed bound of 0.5 m/s slides
#: a block 0.05 m at friction 0.25).
DISTANCE = 0.05
#: The block's resting height above the floor (half its edge), CausalWorld's cylindrical z.
_HEIGHT = 0.0325
_DIRECTIONS = (0.0, np.pi / 2, np.pi, -np.pi / 2)
G = 9.81


def best_speed(friction: float, distance: float = DISTANCE) -> float:
    """``sqrt(2 mu g D)``: the speed that slides the block ``distance`` on ``friction``."""
    return float(np.sqrt(2 * friction * G * distance))


@dataclass
class KickWorld:
    """Pushing with the protocol's confounders (mass and friction, latched and read back from
    pybullet), the block at the centre and the goal :data:`DISTANCE` ahead."""

    protocol: ConfounderProtocol
    distance: float = DISTANCE

    def __post_init__(self) -> None:
        # gymnasium: imported where used, not at start-up
        from cfdata.sim.env import CausalWorldEnv
        from cftrain.common.wrappers import LatchedConfounders

        ranges = self.protocol.ranges
        self.base = CausalWorldEnv("pushing", space=Space.AB, seed=0, ranges=ranges)
        self.env = LatchedConfounders(self.base, ranges)

    def reset(self, seed: int) -> tuple[np.ndarray, dict]:
        """Episode ``seed``: confounders, direction and poses latched, the fingers raised."""
        theta = _DIRECTIONS[np.random.default_rng([seed, 1]).integers(len(_DIRECTIONS))]
        poses = [
            Intervention(Target.BLOCK_POSE, (0.0, 0.0, _HEIGHT, 0.0), space=Space.AB),
            Intervention(Target.GOAL_POSE, (self.distance, theta, _HEIGHT, 0.0), space=Space.AB),
        ]
        _, info = self.env.reset(seed=seed, options={"interventions": poses})
        obs = self.base.raise_fingers()
        return obs, {**info, "direction": float(theta)}

    def speed_bound(self) -> float:
        """CausalWorld's bound on each component of the block's linear velocity (m/s)."""
        return float(np.min(self.base.object_bound("tool_block", "linear_velocity")[1]))

    def kick(self, speed: float, direction: float) -> float:
        """Set the block's velocity to ``speed`` along ``direction`` (PRIVILEGED); returns the
        speed pybullet then holds (m/s)."""
        if not 0 <= speed <= self.speed_bound():
            raise ValueError(f"a kick of {speed} m/s is outside 0:{self.speed_bound()}")
        v = [speed * np.cos(direction), speed * np.sin(direction), 0.0]
        return self.base.set_object_velocity(v, "tool_block")

    def position(self) -> np.ndarray:
        """The block's (x, y) in the world frame, m."""
        return self.base.view().object_position("tool_block")[:2]

    def close(self) -> None:
        self.env.close()


def run_kick(world: KickWorld, speed: float, seed: int, steps: int) -> dict:
    """One seeded episode kicked at ``speed``: the score, the speed pybullet held after the
    kick, the block's slide along the goal's direction and the confounders."""
    obs, info = world.reset(seed)
    start = world.position()
    theta = info["direction"]
    held = world.kick(speed, theta)
    fs = rollout(world.base, HoldStill(), obs, steps).fractional_success
    moved = world.position() - start
    return {
        "full_integrated": float(np.mean(fs)),
        "speed_held": held,
        "slide": float(moved @ [np.cos(theta), np.sin(theta)]),
        "confounders": {k: v[0] for k, v in info["confounders"].items()},
    }


def kick_key(speed: float) -> str:
    return "hold" if speed == 0 else f"kick={speed:g}"


def score_kick_cell(
    protocol: ConfounderProtocol, seeds: list[int], speeds: list[float], steps: int
) -> dict:
    """Every speed (and the unkicked floor ``hold``) on the same seeded episodes of one cell:
    name -> scores (E,), the slides, the manipulation check's changed flags and the
    confounders."""
    world = KickWorld(protocol)
    names = {kick_key(v): v for v in [0.0, *speeds]}
    out: dict = {key: {n: [] for n in names} for key in ("scores", "slide", "changed")}
    confounders = []
    try:
        bound = world.speed_bound()
        for s in seeds:
            for name, v in names.items():
                row = run_kick(world, v, s, steps)
                out["scores"][name].append(row["full_integrated"])
                out["slide"][name].append(row["slide"])
                out["changed"][name].append(float(row["speed_held"] > TOLERANCE * bound))
            confounders.append(row["confounders"])
    finally:
        world.close()
    return {**out, "confounders": confounders, "seeds": list(seeds)}


def control_voi(
    speeds: list[float], cells: list[dict], grid, seed: int = 0, shuffles: int = 20
) -> dict:
    """The control through the map's code (:func:`cftrain.analysis.voi.knob_voi`) from the cells of
    :func:`score_kick_cell`, plus what says whether the instrument works: the VoI with the
    cells' friction labels shuffled (:func:`cftrain.analysis.voi.shuffled_cells`; mean and range
    over ``shuffles`` shuffles, and how many say "has value"), the physical best speed of each cell
    (``sqrt(2 mu g D)`` at its episodes' mean friction, read back from pybullet) and the mean
    slide per speed."""

    scores = np.array([[c["scores"][kick_key(v)] for v in speeds] for c in cells])  # (C, K, E)
    changed = np.array([[c["changed"][kick_key(v)] for v in speeds] for c in cells])
    result = knob_voi(speeds, scores, grid, seed, changed)
    rng = np.random.default_rng(seed)
    shuffled = [cross_validated(shuffled_cells(scores, rng), seed + i) for i in range(shuffles)]
    vois = [s["voi"] for s in shuffled]
    friction = [float(np.mean([e["floor_friction"] for e in c["confounders"]])) for c in cells]
    return {
        **result,
        "shuffled": {
            "voi_mean": float(np.mean(vois)),
            "voi_range": [float(min(vois)), float(max(vois))],
            "lower_bound_above_0": int(sum(s["ci95"][0] > 0 for s in shuffled)),
            "shuffles": shuffles,
        },
        "friction_mean": friction,
        "best_speed_physics": [best_speed(f) for f in friction],
        "slide_mean": [[float(np.mean(c["slide"][kick_key(v)])) for v in speeds] for c in cells],
        "hold": [float(np.mean(c["scores"]["hold"])) for c in cells],
    }
