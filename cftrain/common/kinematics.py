"""The TriFinger's fingertip Jacobians, from the robot's own pybullet model.

A knob that pushes with the fingertips (``squeeze``, :mod:`cftrain.common.knobs`) turns a force
at each tip into joint torques, ``tau = J^T F``. The Jacobians come from pybullet's
``calculateJacobian`` on the CausalWorld robot of the episode (its own URDF and physics client;
nothing is re-typed), at the joint positions the observation gives, so the knob acts on what a
deployed controller would see. The tip links and the bounds that turn normalised tip positions
back into metres are CausalWorld's own.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

#: pybullet link indices of the fingertips (CausalWorld's ``_compute_end_effector_positions``).
TIP_LINKS = (5, 10, 15)


@dataclass(frozen=True)
class Kinematics:
    """Fingertip Jacobians of one CausalWorld robot: its pybullet client and body, its nine
    revolute joints, and the observation's bounds of the tip positions (low, high), (9,) each."""

    client: int
    body: int
    joints: tuple[int, ...]
    tips_low: np.ndarray
    tips_high: np.ndarray

    @classmethod
    def of(cls, robot) -> Kinematics:
        """The kinematics of a ``causal_world`` ``TriFingerRobot`` (``env._cw._robot``)."""
        # causal_world: imported where used, not at start-up
        from causal_world.configs.world_constants import WorldConstants

        client = robot._pybullet_client_w_o_goal_id
        if client is None:
            client = robot._pybullet_client_full_id
        bounds = robot._robot_observations
        key = "end_effector_positions"
        return cls(
            client=client,
            body=WorldConstants.ROBOT_ID,
            joints=tuple(robot._revolute_joint_ids),
            tips_low=np.asarray(bounds._lower_bounds[key], np.float64),
            tips_high=np.asarray(bounds._upper_bounds[key], np.float64),
        )

    def tips(self, normalised: np.ndarray) -> np.ndarray:
        """(3, 3) fingertip positions in metres from their normalised observation (9,)."""
        lo, hi = self.tips_low, self.tips_high
        return (lo + (np.asarray(normalised, np.float64) + 1.0) / 2.0 * (hi - lo)).reshape(3, 3)

    def jacobians(self, q: np.ndarray) -> np.ndarray:
        """(3, 3, 9): each fingertip's linear Jacobian (metres per radian) at joint positions
        ``q`` (9,) rad."""
        # pybullet: imported where used, not at start-up
        import pybullet

        q = [float(x) for x in q]
        zeros = [0.0] * len(q)
        out = np.empty((len(TIP_LINKS), 3, len(q)))
        for i, link in enumerate(TIP_LINKS):
            linear, _ = pybullet.calculateJacobian(
                self.body, link, [0.0, 0.0, 0.0], q, zeros, zeros, physicsClientId=self.client
            )
            out[i] = np.asarray(linear)
        return out
