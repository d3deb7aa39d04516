"""The scene channels of a recording: what a generic viewer (Foxglove, Rerun's MCAP importer)
needs to show the robot and every object, goal and obstacle of the task (its shapes,
:mod:`cfdata.data.shapes`) from the file alone, in physical units.

- ``/robot_description`` (``std_msgs/msg/String``, CDR; once): the scene URDF
  (:func:`cfdata.data.urdf.scene_urdf`): the TriFinger with its joint and link names, a ``world``
  root, and every shape as a box (or sphere) link of its recorded size. Its meshes are
  ``package://robot_properties_fingers/...``: a viewer finds them with the causal-world assets
  on ``ROS_PACKAGE_PATH``.
- ``/tf`` (``foxglove.FrameTransforms``): per episode, the fixed joints once at its first step;
  per step, ``world`` -> each shape (``tool_block``, ``goal_block``; stacking2's
  ``tool_block_1`` ...) and every actuated joint, parent link to child link.
- ``/joint_states`` (``foxglove.JointStates``): the 9 joint positions and velocities, by URDF
  joint name.
- ``/scene`` (``foxglove.SceneUpdate``): every shape as a cube (a sphere for reaching's goals)
  in its ``/tf`` frame, once per episode and again when a size changes (``/tf`` moves them).

The per-step messages of an episode are one message per channel, refilled and serialised for
each step (:func:`cfdata.format.codec.serialise_rows`).
"""

from __future__ import annotations

import struct
from collections.abc import Callable, Sequence

import numpy as np
from foxglove_schemas_protobuf.FrameTransforms_pb2 import FrameTransforms
from foxglove_schemas_protobuf.JointState_pb2 import JointState
from foxglove_schemas_protobuf.JointStates_pb2 import JointStates
from foxglove_schemas_protobuf.SceneUpdate_pb2 import SceneUpdate

from cfdata.data.layout import JOINT_NAMES, LAYOUT, ROOT_FRAME, ObservationLayout
from cfdata.data.shapes import Shape, shapes
from cfdata.data.urdf import Kinematics, scene_urdf
from cfdata.format import schema
from cfdata.format.codec import serialise_rows

_NS = 1_000_000_000
#: ROS 2's ``std_msgs/msg/String``: the schema Rerun's importer and ROS tools read a
#: ``robot_description`` from.
STRING_SCHEMA = ("std_msgs/msg/String", "ros2msg", b"string data")


def cdr_string(text: str) -> bytes:
    """A ``std_msgs/msg/String`` in little-endian CDR: header, length (with the NUL), bytes."""
    data = text.encode() + b"\0"
    return b"\x00\x01\x00\x00" + struct.pack("<I", len(data)) + data


def _stamp(msg, t: int) -> None:
    msg.seconds, msg.nanos = divmod(t, _NS)


def _stamps(times: list[int]) -> tuple[np.ndarray, np.ndarray]:
    """Log times (N,) in ns -> their timestamps' seconds and nanos (N,) each."""
    return np.divmod(np.asarray(times, dtype=np.int64), _NS)


def _transforms_setter(tf: FrameTransforms, n_shapes: int) -> Callable[[Sequence], None]:
    """One step's numbers into /tf: the stamp (seconds, nanos) of every frame, each shape's
    translation and rotation (7 each), each actuated joint's rotation (4 each)."""
    stamps = [f.timestamp for f in tf.transforms]
    poses = [(f.translation, f.rotation) for f in tf.transforms[:n_shapes]]
    joints = [f.rotation for f in tf.transforms[n_shapes:]]

    def set_row(row: Sequence) -> None:
        sec = row[0]
        nanos = row[1]
        for stamp in stamps:
            stamp.seconds = sec
            stamp.nanos = nanos
        k = 2
        for v, r in poses:
            v.x, v.y, v.z = row[k : k + 3]
            r.x, r.y, r.z, r.w = row[k + 3 : k + 7]
            k += 7
        for r in joints:
            r.x, r.y, r.z, r.w = row[k : k + 4]
            k += 4

    return set_row


def _joint_states() -> JointStates:
    return JointStates(joints=[JointState(name=name) for name in JOINT_NAMES])


def _joints_setter(js: JointStates) -> Callable[[Sequence], None]:
    """One step's numbers into /joint_states: the stamp, then the positions, then the
    velocities of the joints in ``JOINT_NAMES`` order."""
    joints = list(js.joints)
    stamp = js.timestamp
    n = len(joints)

    def set_row(row: Sequence) -> None:
        stamp.seconds = row[0]
        stamp.nanos = row[1]
        for j, joint in enumerate(joints):
            joint.position = row[2 + j]
            joint.velocity = row[2 + n + j]

    return set_row


class SceneChannels:
    """Writes the scene channels through ``add(topic, t_ns, message, seq)`` (a message the
    writer serialises), ``add_raw(topic, t_ns, data, seq)`` (bytes already serialised) and
    ``add_run(topic, t_ns, data)`` (a run of serialised messages, one per log time, their
    sequence numbers 0, 1, ...).

    ``urdf``: the robot URDF (the recording header's ``robot_urdf``); without it only the shapes
    are written. ``layout``: the recording's observation layout (its shapes).
    """

    def __init__(
        self,
        add: Callable,
        add_raw: Callable,
        add_run: Callable,
        urdf: str | None,
        layout: ObservationLayout = LAYOUT,
    ) -> None:
        self._add = add
        self._add_raw = add_raw
        self._add_run = add_run
        self.urdf = urdf
        self.layout = layout
        self.shapes: tuple[Shape, ...] = shapes(layout)
        self.kinematics = Kinematics(urdf) if urdf else None
        self._described = False

    def episode(self, raw: np.ndarray, t_ns: np.ndarray) -> None:
        """The scene of one episode: observations ``raw`` (N+1, D) in physical units, log times
        ``t_ns`` (N+1,)."""
        if not self._described and self.urdf:
            first = raw[:1]
            described = scene_urdf(self.urdf, [(s, s.sizes(first)[0]) for s in self.shapes])
            self._add_raw(schema.TOPIC_ROBOT_DESCRIPTION, int(t_ns[0]), cdr_string(described))
            self._described = True
        times = t_ns.tolist()
        if self.kinematics is not None:
            self._fixed(times[0])
        self._moving(raw, times)
        self._joints(raw, times)
        self._cubes(raw, times)

    def _fixed(self, t: int) -> None:
        tf = FrameTransforms()
        for j in self.kinematics.fixed:
            f = tf.transforms.add(parent_frame_id=j.parent, child_frame_id=j.child)
            _stamp(f.timestamp, t)
            f.translation.x, f.translation.y, f.translation.z = j.xyz.tolist()
            f.rotation.x, f.rotation.y, f.rotation.z, f.rotation.w = j.quat.tolist()
        self._add(schema.TOPIC_TF, t, tf)

    def _moving(self, raw: np.ndarray, times: list[int]) -> None:
        columns = [*_stamps(times)]
        for s in self.shapes:
            columns += [*s.positions(raw).T, *s.rotations(raw).T]
        if self.kinematics is not None:
            q = raw[:, self.layout.slice("robot.joint_positions")]
            turns = self.kinematics.actuated_rotations(q)  # (N+1, 9, 4)
            columns += list(turns.reshape(len(raw), -1).T)
        n = len(self.shapes)
        rows = serialise_rows(self._transforms, lambda tf: _transforms_setter(tf, n), columns)
        self._add_run(schema.TOPIC_TF, times, rows)

    def _transforms(self) -> FrameTransforms:
        """A step's /tf message before its numbers: each shape's frame, then one per actuated
        joint (its translation is fixed: set here)."""
        tf = FrameTransforms()
        for s in self.shapes:
            tf.transforms.add(parent_frame_id=ROOT_FRAME, child_frame_id=s.name)
        for j in self.kinematics.actuated if self.kinematics is not None else ():
            frame = tf.transforms.add(parent_frame_id=j.parent, child_frame_id=j.child)
            frame.translation.x, frame.translation.y, frame.translation.z = j.xyz.tolist()
        return tf

    def _joints(self, raw: np.ndarray, times: list[int]) -> None:
        q = raw[:, self.layout.slice("robot.joint_positions")]
        dq = raw[:, self.layout.slice("robot.joint_velocities")]
        columns = [*_stamps(times), *q.T, *dq.T]
        self._add_run(
            schema.TOPIC_JOINTS, times, serialise_rows(_joint_states, _joints_setter, columns)
        )

    def _cubes(self, raw: np.ndarray, times: list[int]) -> None:
        """Every shape as a cube (or sphere) in its own ``/tf`` frame (so a viewer moves it
        with ``/tf``): one update at the episode's first step, and one at every step where a
        size changes (a size intervention)."""
        update = SceneUpdate()
        cubes = []
        for s in self.shapes:
            entity = update.entities.add(id=s.name, frame_id=s.name)
            cube = entity.cubes.add() if s.geometry == "box" else entity.spheres.add()
            cube.pose.orientation.w = 1.0  # at the frame's origin, along its axes
            cube.color.r, cube.color.g, cube.color.b, cube.color.a = s.color
            cubes.append((entity, cube, s.sizes(raw)))
        sizes = np.concatenate([c[2] for c in cubes], axis=1)  # (N+1, 3 per shape)
        changed = np.flatnonzero(np.any(sizes[1:] != sizes[:-1], axis=1)) + 1
        for i in [0, *changed.tolist()]:
            t = times[i]
            for entity, cube, size in cubes:
                _stamp(entity.timestamp, t)
                cube.size.x, cube.size.y, cube.size.z = size[i].tolist()
            self._add(schema.TOPIC_SCENE, t, update, i)
