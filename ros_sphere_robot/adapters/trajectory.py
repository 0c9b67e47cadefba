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
Planned references <-> trajectory messages (pure functions, one per direction).

A core :class:`~ros_sphere_robot.core.reference.Trajectory` is sampled at a fixed rate into
two messages that share the header (stamp = the trajectory's start time ``t = 0``, frame = the
floor frame) and the sample times ``time_from_start``:

``planned_trajectory`` (trajectory_msgs/JointTrajectory)
    joints ``pendulum_q1``, ``pendulum_q2``: ``positions`` q [rad], ``velocities`` q_dot
    [rad/s], ``accelerations`` q_ddot [rad/s^2], ``effort`` the feedforward torques tau_ff
    [N m] (about the gimbal axes e1, e2, as ``effort_cmd``).
``planned_shell_trajectory`` (trajectory_msgs/MultiDOFJointTrajectory)
    one joint ``shell``: ``transforms`` = shell centre (x, y, R) [m] and orientation (shell ->
    floor, x, y, z, w); ``velocities`` = centre velocity (linear, rolling without slip:
    R (omega_y, -omega_x, 0)) [m/s] and omega (angular) [rad/s]; ``accelerations`` = centre
    acceleration [m/s^2] and omega_dot [rad/s^2]. **Twists are in floor axes** (the header
    frame), not the moving shell frame: a trajectory is a reference in the floor frame, and
    the core's omega is in floor axes. (``odom`` follows REP 105 instead: child-frame twist.)

:func:`messages_to_trajectory` rebuilds a core ``SampledTrajectory`` from the pair, for the
controller node; :func:`trajectory_to_path` and :func:`path_marker` give the planned centre
path for display.
"""

from __future__ import annotations

import math

from builtin_interfaces.msg import Duration
from geometry_msgs.msg import Point, Transform, Twist
from nav_msgs.msg import Path
import numpy as np
from numpy.typing import ArrayLike, NDArray

from ros_sphere_robot.adapters.paths import (ns_to_stamp, seconds_to_duration, stamp_to_ns,
                                             xy_to_path)
from ros_sphere_robot.adapters.plan_wire import JointTrajectoryArrays, ShellTrajectoryArrays
from ros_sphere_robot.adapters.state import JOINT_NAMES
from ros_sphere_robot.core.errors import InvalidInputError
from ros_sphere_robot.core.kinematics import centre_velocities
# sample_times is re-exported: part of this module's API
from ros_sphere_robot.core.reference import ReferenceArrays, sample_times, SampledTrajectory

from std_msgs.msg import ColorRGBA, Header
from trajectory_msgs.msg import (JointTrajectory, JointTrajectoryPoint, MultiDOFJointTrajectory,
                                 MultiDOFJointTrajectoryPoint)
from visualization_msgs.msg import Marker, MarkerArray

__all__ = ['JOINT_NAMES', 'SHELL_JOINT', 'PATH_MARKER_NS', 'sample_times',
           'trajectory_to_joint_trajectory', 'trajectory_to_shell_trajectory',
           'messages_to_trajectory', 'arrays_to_trajectory', 'trajectory_to_path',
           'path_marker']

SHELL_JOINT = 'shell'
PATH_MARKER_NS = 'planned_path'
_NS = 1_000_000_000


def _seconds(d: Duration) -> float:
    return d.sec + d.nanosec * 1e-9


def trajectory_to_joint_trajectory(samples: ReferenceArrays, start_ns: int,
                                   frame_id: str = 'odom') -> JointTrajectory:
    """
    Build ``planned_trajectory`` from samples of a trajectory.

    Parameters
    ----------
    samples : ReferenceArrays
        Vectorised samples (``Trajectory.sample_many(ts)``): ``t`` (K,), ``q``, ``q_dot``,
        ``q_ddot``, ``tau_ff`` (K, 2).
    start_ns : int
        Start time of the trajectory (``t = 0``) on the node clock [ns]: the header stamp.
    frame_id : str
        Header frame (the floor frame).

    Returns
    -------
    trajectory_msgs.msg.JointTrajectory

    """
    t = np.atleast_1d(np.asarray(samples.t, dtype=float))
    q, qd, qdd, tau = (np.asarray(a, dtype=float).reshape(len(t), 2)
                       for a in (samples.q, samples.q_dot, samples.q_ddot, samples.tau_ff))
    msg = JointTrajectory(header=Header(frame_id=frame_id, stamp=ns_to_stamp(start_ns)),
                          joint_names=list(JOINT_NAMES))
    msg.points = [JointTrajectoryPoint(positions=q[k].tolist(), velocities=qd[k].tolist(),
                                       accelerations=qdd[k].tolist(), effort=tau[k].tolist(),
                                       time_from_start=seconds_to_duration(t[k]))
                  for k in range(len(t))]
    return msg


def _twist(linear: NDArray[np.float64], angular: NDArray[np.float64]) -> Twist:
    tw = Twist()
    tw.linear.x, tw.linear.y, tw.linear.z = (float(v) for v in linear)
    tw.angular.x, tw.angular.y, tw.angular.z = (float(v) for v in angular)
    return tw


def trajectory_to_shell_trajectory(samples: ReferenceArrays, start_ns: int, radius: float,
                                   frame_id: str = 'odom') -> MultiDOFJointTrajectory:
    """
    Build ``planned_shell_trajectory`` from samples of a trajectory.

    Parameters
    ----------
    samples : ReferenceArrays
        Vectorised samples: ``t`` (K,), ``position`` (K, 2), ``quaternion`` (K, 4),
        ``omega``, ``omega_dot`` (K, 3) in floor axes.
    start_ns : int
        Start time of the trajectory [ns]: the header stamp.
    radius : float
        Shell radius R [m]: the centre height and the rolling constraint.
    frame_id : str
        Header frame (the floor frame); twists are expressed in its axes.

    Returns
    -------
    trajectory_msgs.msg.MultiDOFJointTrajectory

    """
    t = np.atleast_1d(np.asarray(samples.t, dtype=float))
    k_n = len(t)
    pos = np.asarray(samples.position, dtype=float).reshape(k_n, 2)
    quat = np.asarray(samples.quaternion, dtype=float).reshape(k_n, 4)
    w = np.asarray(samples.omega, dtype=float).reshape(k_n, 3)
    wd = np.asarray(samples.omega_dot, dtype=float).reshape(k_n, 3)
    v, a = centre_velocities(w, radius), centre_velocities(wd, radius)
    msg = MultiDOFJointTrajectory(header=Header(frame_id=frame_id, stamp=ns_to_stamp(start_ns)),
                                  joint_names=[SHELL_JOINT])
    points = []
    for k in range(k_n):
        tf = Transform()
        tf.translation.x, tf.translation.y = float(pos[k, 0]), float(pos[k, 1])
        tf.translation.z = float(radius)
        tf.rotation.x, tf.rotation.y, tf.rotation.z, tf.rotation.w = (float(c) for c in quat[k])
        points.append(MultiDOFJointTrajectoryPoint(
            transforms=[tf], velocities=[_twist(v[k], w[k])],
            accelerations=[_twist(a[k], wd[k])], time_from_start=seconds_to_duration(t[k])))
    msg.points = points
    return msg


def messages_to_trajectory(joints: JointTrajectory,
                           shell: MultiDOFJointTrajectory) -> tuple[SampledTrajectory, int]:
    """
    Rebuild a core trajectory from ``planned_trajectory`` and ``planned_shell_trajectory``.

    Parameters
    ----------
    joints : trajectory_msgs.msg.JointTrajectory
        Joints :data:`JOINT_NAMES` (any order) with positions, velocities, accelerations and
        effort at every point.
    shell : trajectory_msgs.msg.MultiDOFJointTrajectory
        Joint :data:`SHELL_JOINT` with a transform, velocity and acceleration at every point.

    Returns
    -------
    trajectory : SampledTrajectory
        As :func:`arrays_to_trajectory`.
    start_ns : int
        Header stamp of the pair: the time of ``t = 0`` [ns].

    Raises
    ------
    InvalidInputError
        As :func:`arrays_to_trajectory`.

    """
    return arrays_to_trajectory(_joint_arrays(joints), _shell_arrays(shell))


def _joint_arrays(msg: JointTrajectory) -> JointTrajectoryArrays:
    names = tuple(msg.joint_names)
    n, k_n = len(names), len(msg.points)
    values = np.empty((4, k_n, n))
    t = np.empty(k_n)
    for k, p in enumerate(msg.points):
        t[k] = _seconds(p.time_from_start)
        for f, attr in enumerate(('positions', 'velocities', 'accelerations', 'effort')):
            v = getattr(p, attr)
            if len(v) != n:
                raise InvalidInputError(f'planned_trajectory point {k} has {len(v)} {attr} '
                                        f'for {n} joints')
            values[f, k] = v
    return JointTrajectoryArrays(stamp_to_ns(msg.header.stamp), msg.header.frame_id, names, t,
                                 values[0], values[1], values[2], values[3])


def _shell_arrays(msg: MultiDOFJointTrajectory) -> ShellTrajectoryArrays:
    names = tuple(msg.joint_names)
    n, k_n = len(names), len(msg.points)
    tf, vel, acc = np.empty((k_n, n, 7)), np.empty((k_n, n, 6)), np.empty((k_n, n, 6))
    t = np.empty(k_n)
    for k, p in enumerate(msg.points):
        t[k] = _seconds(p.time_from_start)
        if not (len(p.transforms) == n and len(p.velocities) == n
                and len(p.accelerations) == n):
            raise InvalidInputError(f'planned_shell_trajectory point {k} lacks a transform, '
                                    'velocity or acceleration for a joint')
        for i in range(n):
            a, b, c = p.transforms[i], p.velocities[i], p.accelerations[i]
            tf[k, i] = (a.translation.x, a.translation.y, a.translation.z, a.rotation.x,
                        a.rotation.y, a.rotation.z, a.rotation.w)
            vel[k, i] = b.linear.x, b.linear.y, b.linear.z, b.angular.x, b.angular.y, b.angular.z
            acc[k, i] = c.linear.x, c.linear.y, c.linear.z, c.angular.x, c.angular.y, c.angular.z
    return ShellTrajectoryArrays(stamp_to_ns(msg.header.stamp), msg.header.frame_id, names, t,
                                 tf, vel, acc)


def arrays_to_trajectory(joints: JointTrajectoryArrays,
                         shell: ShellTrajectoryArrays) -> tuple[SampledTrajectory, int]:
    """
    Rebuild a core trajectory from decoded ``planned_trajectory`` / ``planned_shell_trajectory``.

    Parameters
    ----------
    joints : JointTrajectoryArrays
        Joints :data:`JOINT_NAMES` (any order) with positions, velocities, accelerations and
        effort at every point (``adapters.plan_wire.decode_joint_trajectory``).
    shell : ShellTrajectoryArrays
        Joint :data:`SHELL_JOINT` with a transform, velocity and acceleration at every point
        (``adapters.plan_wire.decode_shell_trajectory``).

    Returns
    -------
    trajectory : SampledTrajectory
        Interpolates the samples; holds the last one after the end. The messages carry
        neither the shell-equation residual nor the segment index: both are zero, and
        ``segment_boundaries`` is ``[0, duration]``. The radius is the centre height.
    start_ns : int
        Header stamp of the pair: the time of ``t = 0`` [ns].

    Raises
    ------
    InvalidInputError
        The two messages do not belong together (stamps, point counts or times differ), a
        joint is missing, or a value is not finite.

    """
    start_ns = joints.stamp_ns
    if shell.stamp_ns != start_ns:
        raise InvalidInputError('planned_trajectory and planned_shell_trajectory have '
                                'different stamps: they are not from the same plan')
    k_n = joints.t.size
    if k_n != shell.t.size or not k_n:
        raise InvalidInputError(f'planned_trajectory has {k_n} points and '
                                f'planned_shell_trajectory {shell.t.size}: they must '
                                'have the same, non-zero number')
    try:
        idx = [joints.joint_names.index(n) for n in JOINT_NAMES]
    except ValueError:
        raise InvalidInputError(f'planned_trajectory must name joints {list(JOINT_NAMES)}, '
                                f'got {list(joints.joint_names)}') from None
    if SHELL_JOINT not in shell.joint_names:
        raise InvalidInputError(f'planned_shell_trajectory must name joint {SHELL_JOINT!r}, '
                                f'got {list(shell.joint_names)}')
    j = shell.joint_names.index(SHELL_JOINT)
    t = joints.t
    bad = np.flatnonzero(np.abs(shell.t - t) > 1e-9)
    if bad.size:
        raise InvalidInputError(f'point {int(bad[0])}: time_from_start differs between the '
                                'joint and the shell trajectory')
    if np.any(np.diff(t) <= 0.0):
        raise InvalidInputError('trajectory times must increase strictly')
    arrays = {'q': joints.positions[:, idx], 'q_dot': joints.velocities[:, idx],
              'q_ddot': joints.accelerations[:, idx], 'tau_ff': joints.effort[:, idx]}
    pos = shell.transforms[:, j, 0:2]
    quat = shell.transforms[:, j, 3:7]
    w, wd = shell.velocities[:, j, 3:6], shell.accelerations[:, j, 3:6]
    for name, arr in [('time', t), ('position', pos), ('quaternion', quat), ('omega', w),
                      ('omega_dot', wd)] + list(arrays.items()):
        if not np.all(np.isfinite(arr)):
            raise InvalidInputError(f'trajectory {name} holds NaN or Inf')
    radius = float(shell.transforms[0, j, 2])
    if not (math.isfinite(radius) and radius > 0.0):
        raise InvalidInputError(f'planned_shell_trajectory centre height {radius!r} is not a '
                                'shell radius (> 0)')
    samples = ReferenceArrays(t=t.copy(), position=np.ascontiguousarray(pos),
                              quaternion=np.ascontiguousarray(quat),
                              omega=np.ascontiguousarray(w), omega_dot=np.ascontiguousarray(wd),
                              q=arrays['q'], q_dot=arrays['q_dot'], q_ddot=arrays['q_ddot'],
                              tau_ff=arrays['tau_ff'], residual=np.zeros((k_n, 3)),
                              segment=np.zeros(k_n, dtype=np.int64))
    return SampledTrajectory(samples, radius), start_ns


def trajectory_to_path(samples: ReferenceArrays, start_ns: int, radius: float,
                       frame_id: str = 'odom') -> Path:
    """
    Build ``planned_path``: the planned shell centre (x, y, R) with the shell orientation.

    Parameters
    ----------
    samples : ReferenceArrays
        Vectorised samples (``position`` (K, 2), ``quaternion`` (K, 4)); a coarse sampling
        (e.g. 20 Hz) is enough for display.
    start_ns : int
        Header stamp [ns].
    radius : float
        Shell radius: the height of the centre [m].
    frame_id : str
        Header frame.

    Returns
    -------
    nav_msgs.msg.Path

    """
    pos = np.asarray(samples.position, dtype=float).reshape(-1, 2)
    quat = np.asarray(samples.quaternion, dtype=float).reshape(-1, 4)
    return xy_to_path(pos, frame_id, start_ns, z=radius, quaternions=quat)


def path_marker(points: ArrayLike, stamp_ns: int, frame_id: str = 'odom', z: float = 0.0,
                width_m: float = 0.01) -> MarkerArray:
    """
    Return the path as one ``LINE_STRIP`` marker (namespace :data:`PATH_MARKER_NS`).

    Parameters
    ----------
    points : array_like, shape (K, 2)
        Floor points [m].
    stamp_ns : int
        Header stamp [ns].
    frame_id : str
        Header frame.
    z : float
        Height of the line [m].
    width_m : float
        Line width [m].

    Returns
    -------
    visualization_msgs.msg.MarkerArray
        One marker, id 0, replaced by the next plan (no lifetime).

    """
    xy = np.asarray(points, dtype=float).reshape(-1, 2)
    m = Marker(ns=PATH_MARKER_NS, id=0, type=Marker.LINE_STRIP, action=Marker.ADD)
    m.header = Header(frame_id=frame_id, stamp=ns_to_stamp(stamp_ns))
    m.pose.orientation.w = 1.0
    m.scale.x = float(width_m)
    m.color = ColorRGBA(r=0.1, g=0.6, b=0.2, a=1.0)
    m.points = [Point(x=float(x), y=float(y), z=float(z)) for x, y in xy]
    return MarkerArray(markers=[m])
