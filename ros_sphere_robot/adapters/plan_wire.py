# Copyright 2026 ros_sphere_robot maintainers
#
# Licensed under the Apache License, Version 2.0 (the "License");
# you may not use this file except in compliance with the License.
# You may obtain a copy of the License at
#
#     http://www.apache.org/licenses/LICENSE-2.0
#
# Unless required by applicable law or agreed to in writing, software
# distributed under the License is distributed on an "AS IS" BASIS,
# WITHOUT WARRANTIES OR CONDITIONS OF ANY KIND, either express or implied.
# See the License for the specific language governing permissions and
# limitations under the License.

"""
Planned trajectories from serialized CDR to arrays, without message objects.

The controller computes on every state arrival; a plan of a few thousand points arrives while
it runs. ``rclpy``'s ``deserialize_message`` builds one Python object per point and field:
for the main job's 5.4 s plan (1086 points of ``planned_trajectory`` and of
``planned_shell_trajectory``) it took 205 ms here, and ``messages_to_trajectory`` 27 ms more
- a 230 ms stall of the control loop, which its supervisor rightly stops. These decoders read
the same bytes into numpy arrays directly (``adapters.trajectory.arrays_to_trajectory`` then
checks them and builds the reference), in a fraction of that (``bench/bench_wire.py``).

Layouts (CDR as in :mod:`ros_sphere_robot.adapters.wire`): ``trajectory_msgs/JointTrajectory``
= header, ``joint_names`` (sequence of string), ``points`` (sequence of
``JointTrajectoryPoint``: ``positions``, ``velocities``, ``accelerations``, ``effort``
(sequences of float64), ``time_from_start`` (int32 sec, uint32 nanosec));
``trajectory_msgs/MultiDOFJointTrajectory`` = header, ``joint_names``, ``points`` (sequence of
``MultiDOFJointTrajectoryPoint``: ``transforms`` (sequence of translation xyz + rotation xyzw),
``velocities``, ``accelerations`` (sequences of linear xyz + angular xyz), ``time_from_start``).
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
from numpy.typing import NDArray

from ros_sphere_robot.adapters.wire import CdrReader
from ros_sphere_robot.core.errors import InvalidInputError

__all__ = ['JointTrajectoryArrays', 'ShellTrajectoryArrays', 'decode_joint_trajectory',
           'decode_shell_trajectory']

FloatArray = NDArray[np.float64]
_NS = 1_000_000_000


@dataclass(frozen=True)
class JointTrajectoryArrays:
    """
    A decoded ``JointTrajectory``.

    Attributes
    ----------
    stamp_ns : int
        Header stamp [ns].
    frame_id : str
        Header frame.
    joint_names : tuple of str
        Names, in the order of the value columns.
    t : ndarray, shape (N,)
        ``time_from_start`` of each point [s].
    positions, velocities, accelerations, effort : ndarray, shape (N, n)
        Per point and joint (``n = len(joint_names)``).

    """

    stamp_ns: int
    frame_id: str
    joint_names: tuple[str, ...]
    t: FloatArray
    positions: FloatArray
    velocities: FloatArray
    accelerations: FloatArray
    effort: FloatArray


@dataclass(frozen=True)
class ShellTrajectoryArrays:
    """
    A decoded ``MultiDOFJointTrajectory``.

    Attributes
    ----------
    stamp_ns : int
        Header stamp [ns].
    frame_id : str
        Header frame.
    joint_names : tuple of str
        Names, in the order of the second axis below.
    t : ndarray, shape (N,)
        ``time_from_start`` of each point [s].
    transforms : ndarray, shape (N, n, 7)
        Translation (x, y, z) [m] and rotation (x, y, z, w) per point and joint.
    velocities, accelerations : ndarray, shape (N, n, 6)
        Linear (x, y, z) and angular (x, y, z) parts per point and joint.

    """

    stamp_ns: int
    frame_id: str
    joint_names: tuple[str, ...]
    t: FloatArray
    transforms: FloatArray
    velocities: FloatArray
    accelerations: FloatArray


def _header(r: CdrReader) -> tuple[int, str, tuple[str, ...], int]:
    sec, nanosec = r.unpack('iI', 8, 4)
    frame_id = r.string()
    (n_names,) = r.unpack('I', 4, 4)
    if n_names > len(r.data):
        raise InvalidInputError('malformed CDR sequence')
    names = tuple(r.string() for _ in range(n_names))
    (n_points,) = r.unpack('I', 4, 4)
    if n_points > len(r.data) // 8:
        raise InvalidInputError('malformed CDR sequence')
    return sec * _NS + nanosec, frame_id, names, n_points


def _values(r: CdrReader, n: int, width: int, what: str, k: int) -> tuple[float, ...]:
    """Read a sequence of ``n`` items of ``width`` doubles each; refuse another count."""
    (count,) = r.unpack('I', 4, 4)
    if count != n:
        raise InvalidInputError(f'point {k} has {count} {what} for {n} joints')
    return r.unpack(f'{n * width}d', 8 * n * width, 8) if n else ()


def decode_joint_trajectory(data: bytes) -> JointTrajectoryArrays:
    """
    Decode serialized ``trajectory_msgs/JointTrajectory`` into arrays.

    Raises
    ------
    InvalidInputError
        Malformed or truncated data, or a point whose arrays do not have one value per joint.

    """
    r = CdrReader(data)
    stamp_ns, frame_id, names, n_points = _header(r)
    n = len(names)
    values = np.empty((4, n_points, n))
    t = np.empty(n_points)
    for k in range(n_points):
        for f, what in enumerate(('positions', 'velocities', 'accelerations', 'effort')):
            values[f, k] = _values(r, n, 1, what, k)
        sec, nanosec = r.unpack('iI', 8, 4)
        t[k] = sec + nanosec * 1e-9
    return JointTrajectoryArrays(stamp_ns, frame_id, names, t, values[0], values[1],
                                 values[2], values[3])


def decode_shell_trajectory(data: bytes) -> ShellTrajectoryArrays:
    """
    Decode serialized ``trajectory_msgs/MultiDOFJointTrajectory`` into arrays.

    Raises
    ------
    InvalidInputError
        Malformed or truncated data, or a point without one transform, velocity and
        acceleration per joint.

    """
    r = CdrReader(data)
    stamp_ns, frame_id, names, n_points = _header(r)
    n = len(names)
    tf = np.empty((n_points, n * 7))
    vel = np.empty((n_points, n * 6))
    acc = np.empty((n_points, n * 6))
    t = np.empty(n_points)
    for k in range(n_points):
        tf[k] = _values(r, n, 7, 'transforms', k)
        vel[k] = _values(r, n, 6, 'velocities', k)
        acc[k] = _values(r, n, 6, 'accelerations', k)
        sec, nanosec = r.unpack('iI', 8, 4)
        t[k] = sec + nanosec * 1e-9
    return ShellTrajectoryArrays(stamp_ns, frame_id, names, t, tf.reshape(n_points, n, 7),
                                 vel.reshape(n_points, n, 6), acc.reshape(n_points, n, 6))
