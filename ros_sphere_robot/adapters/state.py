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
Robot state and motor torques <-> ROS messages; pure functions, one per direction.

Message conventions (REP 103 / REP 105; the state layout is that of ``core/model.py``)
-------------------------------------------------------------------------------------
``nav_msgs/Odometry`` (topic ``odom``)
    ``header.frame_id`` is the floor frame (``'odom'`` by default), ``child_frame_id`` the
    shell (``'base_link'``, a frame fixed to the rolling shell at its centre).
    ``pose.pose``: shell centre ``(x, y, R)`` [m] and shell orientation (shell -> floor).
    ``twist.twist`` is expressed **in the child frame** as REP 105 / nav_msgs require:
    ``linear = R_shell^T v_centre`` with ``v_centre = omega x (R e_z)`` (rolling without
    slip), ``angular = R_shell^T omega`` (omega in floor axes in the core). Because the shell
    frame rolls, these body-frame components rotate even on a straight run; consumers that
    want floor-frame velocities rotate them back with the pose's orientation, as
    :func:`state_from_messages` does.
    Covariances follow the plant's measurement noise (``MeasurementNoise``): pose diag
    ``(s_p^2, s_p^2, 0, s_o^2, s_o^2, s_o^2)``; the twist, a linear function ``M omega`` of
    the measured angular velocity, gets ``s_w^2 M M^T`` (full 6x6). Zero noise gives zero
    covariance (an exact simulation).
``sensor_msgs/JointState`` (topic ``joint_states``)
    Joints ``pendulum_q1``, ``pendulum_q2`` (gimbal angles q1, q2 [rad]); ``velocity`` the
    gimbal rates [rad/s]; ``effort`` the motor torques applied over the last step [N m].
``std_msgs/Float64MultiArray`` (topic ``effort_cmd``)
    ``data = [tau1, tau2]`` [N m], torques about the gimbal axes e1, e2 (``core/model.py``);
    one dimension labelled ``'pendulum_q1,pendulum_q2'``.
"""

from __future__ import annotations

from typing import Sequence

from builtin_interfaces.msg import Time
from nav_msgs.msg import Odometry
import numpy as np
from numpy.typing import ArrayLike, NDArray

from ros_sphere_robot.core.errors import InvalidInputError
from ros_sphere_robot.core.kinematics import centre_velocity, quat_to_matrix
from ros_sphere_robot.core.model import SphereState
from ros_sphere_robot.core.perturbations import MeasurementNoise

from sensor_msgs.msg import JointState
from std_msgs.msg import Float64MultiArray, MultiArrayDimension

__all__ = ['JOINT_NAMES', 'EFFORT_LABEL', 'odometry_from_state', 'joint_state_from_state',
           'state_from_messages', 'effort_to_msg', 'effort_from_msg', 'pose_covariance',
           'twist_covariance']

JOINT_NAMES = ('pendulum_q1', 'pendulum_q2')
EFFORT_LABEL = ','.join(JOINT_NAMES)
# v_centre = radius * _ROLL @ omega: (vx, vy, vz) = R (omega_y, -omega_x, 0)
_ROLL = np.array([[0.0, 1.0, 0.0], [-1.0, 0.0, 0.0], [0.0, 0.0, 0.0]])


def pose_covariance(noise: MeasurementNoise | None) -> NDArray[np.float64]:
    """
    Return the 6x6 pose covariance (x, y, z, rot x, rot y, rot z) of the measurement noise.

    Parameters
    ----------
    noise : MeasurementNoise or None
        Noise standard deviations; None means exact (zero covariance).

    Returns
    -------
    ndarray, shape (6, 6)
        Diagonal ``(s_p^2, s_p^2, 0, s_o^2, s_o^2, s_o^2)``; z is exactly the radius.

    """
    if noise is None:
        return np.zeros((6, 6))
    sp, so = noise.position ** 2, noise.orientation ** 2
    return np.diag([sp, sp, 0.0, so, so, so])


def twist_covariance(noise: MeasurementNoise | None, quaternion: ArrayLike,
                     radius: float) -> NDArray[np.float64]:
    """
    Return the 6x6 child-frame twist covariance implied by isotropic omega noise.

    Parameters
    ----------
    noise : MeasurementNoise or None
        Noise standard deviations; None means exact (zero covariance).
    quaternion : array_like, shape (4,)
        Shell orientation (x, y, z, w).
    radius : float
        Shell radius R [m].

    Returns
    -------
    ndarray, shape (6, 6)
        ``s_w^2 M M^T`` with ``M = [R_s^T R _ROLL; R_s^T]`` the map from the floor-frame omega
        to the body-frame (linear, angular) twist.

    """
    if noise is None or noise.omega == 0.0:
        return np.zeros((6, 6))
    rot_t = quat_to_matrix(quaternion).T
    m = np.vstack([rot_t @ (radius * _ROLL), rot_t])
    return noise.omega ** 2 * (m @ m.T)


def odometry_from_state(state: SphereState, stamp: Time, radius: float,
                        frame_id: str = 'odom', child_frame_id: str = 'base_link',
                        noise: MeasurementNoise | None = None) -> Odometry:
    """
    Convert a (measured) robot state to ``nav_msgs/Odometry`` (conventions: module docstring).

    Parameters
    ----------
    state : SphereState
        The state to publish.
    stamp : builtin_interfaces.msg.Time
        Header stamp (the node clock's time of the state).
    radius : float
        Shell radius R [m]: the centre height and the rolling constraint.
    frame_id, child_frame_id : str
        Floor frame and shell frame names.
    noise : MeasurementNoise, optional
        Measurement noise the covariances are built from.

    Returns
    -------
    nav_msgs.msg.Odometry
        The message.

    """
    msg = Odometry()
    msg.header.stamp = stamp
    msg.header.frame_id = frame_id
    msg.child_frame_id = child_frame_id
    pose = msg.pose.pose
    pose.position.x, pose.position.y = float(state.position[0]), float(state.position[1])
    pose.position.z = float(radius)
    qx, qy, qz, qw = (float(v) for v in state.quaternion)
    pose.orientation.x, pose.orientation.y, pose.orientation.z = qx, qy, qz
    pose.orientation.w = qw
    rot_t = quat_to_matrix(state.quaternion).T
    v = rot_t @ centre_velocity(state.omega, radius)
    w = rot_t @ state.omega
    tw = msg.twist.twist
    tw.linear.x, tw.linear.y, tw.linear.z = (float(c) for c in v)
    tw.angular.x, tw.angular.y, tw.angular.z = (float(c) for c in w)
    msg.pose.covariance = pose_covariance(noise).ravel().tolist()
    msg.twist.covariance = twist_covariance(noise, state.quaternion, radius).ravel().tolist()
    return msg


def joint_state_from_state(state: SphereState, effort: ArrayLike, stamp: Time) -> JointState:
    """
    Convert the gimbal part of a state and the applied torques to ``sensor_msgs/JointState``.

    Parameters
    ----------
    state : SphereState
        Provides q (2,) [rad] and q_dot (2,) [rad/s].
    effort : array_like, shape (2,)
        Motor torques applied [N m].
    stamp : builtin_interfaces.msg.Time
        Header stamp.

    Returns
    -------
    sensor_msgs.msg.JointState
        Joints :data:`JOINT_NAMES`.

    """
    tau = np.asarray(effort, dtype=float).reshape(2)
    msg = JointState(name=list(JOINT_NAMES), position=[float(v) for v in state.q],
                     velocity=[float(v) for v in state.q_dot], effort=[float(v) for v in tau])
    msg.header.stamp = stamp
    return msg


def _joint_values(msg: JointState, field: str, names: Sequence[str]) -> list[float]:
    values = list(getattr(msg, field))
    if len(values) != len(msg.name):
        raise InvalidInputError(f'joint_states.{field} has {len(values)} entries for '
                                f'{len(msg.name)} names')
    index = {n: i for i, n in enumerate(msg.name)}
    try:
        return [float(values[index[n]]) for n in names]
    except KeyError as exc:
        raise InvalidInputError(f'joint_states lacks joint {exc.args[0]!r} '
                                f'(has {list(msg.name)})') from None


def state_from_messages(odom: Odometry, joints: JointState) -> SphereState:
    """
    Rebuild the robot state from an ``Odometry`` and a ``JointState`` (inverse conversion).

    Parameters
    ----------
    odom : nav_msgs.msg.Odometry
        Pose in the floor frame, twist in the shell frame (module docstring).
    joints : sensor_msgs.msg.JointState
        Must name both :data:`JOINT_NAMES` (any order) with positions and velocities.

    Returns
    -------
    SphereState
        Position, orientation, omega (rotated back to floor axes), q and q_dot.

    Raises
    ------
    InvalidInputError
        Missing joints, mismatched array lengths, non-finite values, a non-unit quaternion.

    """
    p = odom.pose.pose
    quat = np.array([p.orientation.x, p.orientation.y, p.orientation.z, p.orientation.w])
    a = odom.twist.twist.angular
    w_body = np.array([a.x, a.y, a.z])
    if not (np.all(np.isfinite(quat)) and np.all(np.isfinite(w_body))):
        raise InvalidInputError('odom holds non-finite orientation or angular velocity')
    if not 0.5 < float(np.linalg.norm(quat)) < 1.5:
        raise InvalidInputError(f'odom orientation is not a unit quaternion: {quat}')
    omega = quat_to_matrix(quat) @ w_body
    return SphereState(position=np.array([p.position.x, p.position.y]), quaternion=quat,
                       omega=omega, q=_joint_values(joints, 'position', JOINT_NAMES),
                       q_dot=_joint_values(joints, 'velocity', JOINT_NAMES))


def effort_to_msg(tau: ArrayLike) -> Float64MultiArray:
    """
    Convert motor torques (2,) [N m] to the ``effort_cmd`` message.

    Raises
    ------
    InvalidInputError
        When ``tau`` is not two finite numbers.

    """
    arr = np.asarray(tau, dtype=float)
    if arr.shape != (2,) or not np.all(np.isfinite(arr)):
        raise InvalidInputError(f'torques must be two finite numbers, got {arr}')
    msg = Float64MultiArray(data=[float(arr[0]), float(arr[1])])
    msg.layout.dim = [MultiArrayDimension(label=EFFORT_LABEL, size=2, stride=2)]
    return msg


def effort_from_msg(msg: Float64MultiArray) -> NDArray[np.float64]:
    """
    Convert an ``effort_cmd`` message to motor torques (2,) [N m].

    Raises
    ------
    InvalidInputError
        When the message does not hold exactly two finite numbers.

    """
    arr = np.asarray(msg.data, dtype=float)
    if arr.shape != (2,):
        raise InvalidInputError(f'effort_cmd must hold 2 torques [tau1, tau2], got {arr.size}')
    if not np.all(np.isfinite(arr)):
        raise InvalidInputError(f'effort_cmd holds non-finite torques {arr.tolist()}')
    return arr
