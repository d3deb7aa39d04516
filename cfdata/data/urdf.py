"""The TriFinger URDF that ships with causal-world, its kinematics, and the scene description a
recording carries so that URDF-aware viewers pose the robot from the file alone.

:func:`scene_urdf` is the robot's URDF with a ``world`` root (the observation frame: the arena
floor; ``base_link`` hangs 11 mm below it) and the tool block and goal as floating links with
box visuals.
:class:`Kinematics` turns joint positions (N, 9) into the transform of every joint, parent link
to child link, as ``/tf`` carries them; composing them gives each link's pose in the world, e.g.
the fingertips (:meth:`Kinematics.tips`).

Quaternions are x, y, z, w. Shapes: ``q`` (N, 9) radians in ``robot.joint_positions`` order.
"""

from __future__ import annotations

import xml.etree.ElementTree as ET
from collections.abc import Sequence
from dataclasses import dataclass
from functools import cache
from importlib.resources import files

import numpy as np

from cfdata.data.layout import JOINT_NAMES, ROOT_FRAME, TIP_FRAMES
from cfdata.data.shapes import Shape

ROBOT_ROOT = "base_link"
#: CausalWorld reports positions from the arena floor, 11 mm above pybullet's origin where the
#: robot's base stands (``WorldConstants.FLOOR_HEIGHT``): base_link is at z = -0.011 m.
FLOOR_HEIGHT = 0.011
#: ``package://`` root of the URDF's meshes (resolved through ``ROS_PACKAGE_PATH``).
MESH_PACKAGE = "robot_properties_fingers"


def assets_dir() -> str:
    """The causal-world assets folder: put it on ``ROS_PACKAGE_PATH`` to resolve the meshes."""
    return str(files("causal_world") / "assets")


@cache
def trifinger_urdf() -> str:
    """The TriFinger (edu) URDF text, as CausalWorld loads it."""
    path = files("causal_world") / "assets" / MESH_PACKAGE / "urdf" / "trifinger_edu.urdf"
    return path.read_text()


@dataclass(frozen=True)
class Joint:
    name: str
    kind: str
    parent: str
    child: str
    xyz: np.ndarray  # (3,)
    quat: np.ndarray  # (4,) the origin's rotation
    axis: np.ndarray  # (3,)


def _floats(text: str | None, default: str) -> np.ndarray:
    return np.array([float(v) for v in (text or default).split()], np.float64)


def quat_from_rpy(rpy: np.ndarray) -> np.ndarray:
    """URDF roll, pitch, yaw (fixed axes x, y, z) -> quaternion (4,)."""
    r, p, y = rpy / 2
    cr = np.cos(r)
    sr = np.sin(r)
    cp = np.cos(p)
    sp = np.sin(p)
    cy = np.cos(y)
    sy = np.sin(y)
    return np.array(
        [
            sr * cp * cy - cr * sp * sy,
            cr * sp * cy + sr * cp * sy,
            cr * cp * sy - sr * sp * cy,
            cr * cp * cy + sr * sp * sy,
        ]
    )


def quat_mul(a: np.ndarray, b: np.ndarray) -> np.ndarray:
    """Hamilton product of quaternions (..., 4)."""
    ax, ay, az, aw = np.moveaxis(a, -1, 0)
    bx, by, bz, bw = np.moveaxis(b, -1, 0)
    return np.stack(
        [
            aw * bx + ax * bw + ay * bz - az * by,
            aw * by - ax * bz + ay * bw + az * bx,
            aw * bz + ax * by - ay * bx + az * bw,
            aw * bw - ax * bx - ay * by - az * bz,
        ],
        axis=-1,
    )


def quat_rotate(q: np.ndarray, v: np.ndarray) -> np.ndarray:
    """Rotate vectors (..., 3) by quaternions (..., 4)."""
    u = q[..., :3]
    w = q[..., 3:]
    t = 2 * np.cross(u, v)
    return v + w * t + np.cross(u, t)


def joints(urdf: str) -> list[Joint]:
    out = []
    for j in ET.fromstring(urdf).iter("joint"):
        origin = j.find("origin")
        axis = j.find("axis")
        out.append(
            Joint(
                name=j.get("name", ""),
                kind=j.get("type", "fixed"),
                parent=j.find("parent").get("link"),  # type: ignore[union-attr]
                child=j.find("child").get("link"),  # type: ignore[union-attr]
                xyz=_floats(origin.get("xyz") if origin is not None else None, "0 0 0"),
                quat=quat_from_rpy(
                    _floats(origin.get("rpy") if origin is not None else None, "0 0 0")
                ),
                axis=_floats(axis.get("xyz") if axis is not None else None, "1 0 0"),
            )
        )
    return out


class Kinematics:
    """Joint transforms of the TriFinger from its URDF."""

    def __init__(self, urdf: str | None = None) -> None:
        by_name = {j.name: j for j in joints(urdf or trifinger_urdf())}
        #: the 9 actuated joints, in ``robot.joint_positions`` order.
        self.actuated = [by_name[n] for n in JOINT_NAMES]
        #: the fixed joints, and ``world`` -> ``base_link`` first.
        root = Joint(
            f"{ROOT_FRAME}_to_{ROBOT_ROOT}",
            "fixed",
            ROOT_FRAME,
            ROBOT_ROOT,
            np.array([0.0, 0.0, -FLOOR_HEIGHT]),
            np.array([0.0, 0.0, 0.0, 1.0]),
            np.array([1.0, 0.0, 0.0]),
        )
        self.fixed = [root, *(j for j in by_name.values() if j.kind == "fixed")]
        self._parent = {j.child: j for j in [*self.fixed, *self.actuated]}

    def actuated_rotations(self, q: np.ndarray) -> np.ndarray:
        """(N, 9) joint angles -> (N, 9, 4): each actuated joint's rotation, parent to child."""
        q = np.asarray(q, np.float64)
        axes = np.stack([j.axis / np.linalg.norm(j.axis) for j in self.actuated])  # (9, 3)
        half = q[..., None] / 2
        turn = np.concatenate([axes * np.sin(half), np.cos(half)], axis=-1)  # (N, 9, 4)
        origin = np.stack([j.quat for j in self.actuated])
        return quat_mul(np.broadcast_to(origin, turn.shape), turn)

    def world_pose(self, link: str, q: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """Position (N, 3) and orientation (N, 4) of ``link`` in the world for angles (N, 9)."""
        q = np.atleast_2d(q)
        rotations = self.actuated_rotations(q)
        chain = []
        while link in self._parent:
            j = self._parent[link]
            chain.append(j)
            link = j.parent
        pos = np.zeros((len(q), 3))
        rot = np.tile([0.0, 0.0, 0.0, 1.0], (len(q), 1))
        for j in reversed(chain):  # from the world down
            pos = pos + quat_rotate(rot, np.broadcast_to(j.xyz, pos.shape))
            if j.kind == "fixed":
                rot = quat_mul(rot, np.broadcast_to(j.quat, rot.shape))
            else:
                rot = quat_mul(rot, rotations[:, self.actuated.index(j)])
        return pos, rot

    def tips(self, q: np.ndarray) -> np.ndarray:
        """Fingertip positions (N, 3, 3) in the world: ``finger_tip_link_0/120/240``."""
        return np.stack([self.world_pose(t, q)[0] for t in TIP_FRAMES], axis=1)


def scene_urdf(robot_urdf: str, objects: Sequence[tuple[Shape, np.ndarray]]) -> str:
    """The robot's URDF with a ``world`` root and every scene shape as a floating link of its
    colour and of the given size (3,) in metres (a box, or a sphere of that diameter)."""

    def link(shape: Shape, size: np.ndarray) -> str:
        if shape.geometry == "box":
            geometry = f'<box size="{" ".join(f"{v:.6g}" for v in size)}"/>'
        else:
            geometry = f'<sphere radius="{size[0] / 2:.6g}"/>'
        rgba = " ".join(f"{c:.6g}" for c in shape.color)
        name = shape.name
        return (
            f'  <link name="{name}"><visual><geometry>{geometry}</geometry>'
            f'<material name="{name}"><color rgba="{rgba}"/></material></visual></link>\n'
            f'  <joint name="{ROOT_FRAME}_to_{name}" type="floating">'
            f'<parent link="{ROOT_FRAME}"/><child link="{name}"/></joint>\n'
        )

    extra = (
        f'  <link name="{ROOT_FRAME}"/>\n'
        f'  <joint name="{ROOT_FRAME}_to_{ROBOT_ROOT}" type="fixed">'
        f'<parent link="{ROOT_FRAME}"/><child link="{ROBOT_ROOT}"/>'
        f'<origin xyz="0 0 {-FLOOR_HEIGHT}" rpy="0 0 0"/></joint>\n'
        + "".join(link(shape, size) for shape, size in objects)
    )
    end = robot_urdf.rindex("</robot>")
    return robot_urdf[:end] + extra + robot_urdf[end:]
