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
Rotation helpers and the thesis's contact coordinates (Montana's equations (2.2)).

Conventions
-----------
* Quaternions are scalar-last (x, y, z, w), like ROS messages and scipy's ``Rotation``; a unit
  quaternion ``quat`` rotates shell-frame vectors into the floor frame, ``v_floor = R v_shell``.
* Angular velocities ``omega`` are in floor (world) axes, so ``quat_dot = 0.5 (omega, 0) * quat``
  (quaternion product, world-frame velocity multiplies from the left).
* Contact coordinates (thesis Sec. 2.2.1): (u_b, v_b) is the contact point on the plane, equal to
  the shell centre (p_x, p_y); (u_o, v_o) the contact point on the sphere and psi the contact
  angle, defined by ``R_shell = (R_y(u_o) R_x(v_o) R_z(psi))^T`` (THESIS_NOTES Sec. 2). With
  this choice the printed Montana equations (2.2) hold exactly::

      u_b' =  R omega_y
      v_b' = -R omega_x
      u_o' = (-sin(psi) omega_x - cos(psi) omega_y) / cos(v_o)
      v_o' =  -cos(psi) omega_x + sin(psi) omega_y
      psi' = -tan(v_o) (sin(psi) omega_x + cos(psi) omega_y) - omega_z

  They are singular at cos(v_o) = 0; the simulator integrates the quaternion instead and uses
  contact coordinates only as outputs.
"""

from __future__ import annotations

import math

import numpy as np
from numpy.typing import ArrayLike, NDArray

from ros_sphere_robot.core.errors import InvalidInputError
from scipy.spatial.transform import Rotation

__all__ = ['rot_x', 'rot_y', 'rot_z', 'quat_to_matrix', 'matrix_to_quat', 'quat_multiply',
           'quat_conjugate', 'quat_from_rotvec', 'quat_to_rotvec', 'quat_derivative',
           'quats_to_matrices', 'quat_matrix_scalar', 'quats_multiply', 'quats_conjugate',
           'quats_from_rotvecs',
           'quats_to_rotvecs', 'matrix_to_quat_unchecked', 'orientation_error', 'wrap_angle',
           'pendulum_direction_shell', 'pendulum_axis', 'gimbal_axes', 'gimbal_from_direction',
           'contact_coordinates', 'contact_to_pose', 'montana_rates', 'centre_velocity',
           'centre_velocities',
           'thesis_state', 'state_from_thesis']


def _array(name: str, value: ArrayLike, shape: tuple[int, ...]) -> NDArray[np.float64]:
    arr = np.asarray(value, dtype=float)
    if arr.shape != shape:
        raise InvalidInputError(f'{name} must have shape {shape}, got {arr.shape}')
    if not np.all(np.isfinite(arr)):
        raise InvalidInputError(f'{name} must be finite, got {arr}')
    return arr


def rot_x(angle: float) -> NDArray[np.float64]:
    """Return the elementary rotation matrix about x by ``angle`` [rad]."""
    c, s = math.cos(angle), math.sin(angle)
    return np.array([[1.0, 0.0, 0.0], [0.0, c, -s], [0.0, s, c]])


def rot_y(angle: float) -> NDArray[np.float64]:
    """Return the elementary rotation matrix about y by ``angle`` [rad]."""
    c, s = math.cos(angle), math.sin(angle)
    return np.array([[c, 0.0, s], [0.0, 1.0, 0.0], [-s, 0.0, c]])


def rot_z(angle: float) -> NDArray[np.float64]:
    """Return the elementary rotation matrix about z by ``angle`` [rad]."""
    c, s = math.cos(angle), math.sin(angle)
    return np.array([[c, -s, 0.0], [s, c, 0.0], [0.0, 0.0, 1.0]])


def quat_to_matrix(quat: ArrayLike) -> NDArray[np.float64]:
    """
    Return the rotation matrix of a quaternion (x, y, z, w); it need not be exactly unit.

    Parameters
    ----------
    quat : array_like, shape (4,)
        Scalar-last quaternion; it is normalised implicitly.

    Returns
    -------
    ndarray, shape (3, 3)
        ``R`` with ``v_floor = R @ v_shell``.

    """
    q = _array('quat', quat, (4,))
    n2 = float(q @ q)
    if n2 < 1e-12:
        raise InvalidInputError('quat must be non-zero')
    return quats_to_matrices(q / math.sqrt(n2))


def matrix_to_quat(rot: ArrayLike) -> NDArray[np.float64]:
    """
    Return the unit quaternion (x, y, z, w), w >= 0, of a rotation matrix (Shepperd's method).

    Parameters
    ----------
    rot : array_like, shape (3, 3)
        Proper rotation matrix.

    Returns
    -------
    ndarray, shape (4,)

    """
    return matrix_to_quat_unchecked(_array('rot', rot, (3, 3)))


def quat_multiply(a: ArrayLike, b: ArrayLike) -> NDArray[np.float64]:
    """Return the Hamilton product ``a * b`` of scalar-last quaternions (rotate by b, then a)."""
    return quats_multiply(_array('a', a, (4,)), _array('b', b, (4,)))


def quat_conjugate(quat: ArrayLike) -> NDArray[np.float64]:
    """Return the conjugate (inverse rotation for a unit quaternion) of (x, y, z, w)."""
    return quats_conjugate(_array('quat', quat, (4,)))


def quat_from_rotvec(rotvec: ArrayLike) -> NDArray[np.float64]:
    """Return the unit quaternion of a rotation vector (axis * angle [rad])."""
    return quats_from_rotvecs(_array('rotvec', rotvec, (3,)))


def quat_to_rotvec(quat: ArrayLike) -> NDArray[np.float64]:
    """Return the rotation vector (axis * angle, angle in [0, pi]) of a quaternion."""
    q = _array('quat', quat, (4,))
    if not q @ q > 0.0:
        raise InvalidInputError('quat must be a non-zero quaternion')
    return Rotation.from_quat(q).as_rotvec()   # one vector: scipy is faster


def orientation_error(quat_a: ArrayLike, quat_b: ArrayLike) -> float:
    """Return the angle of the rotation between two orientations (x, y, z, w) [rad]."""
    ax, ay, az, aw = (float(v) for v in np.asarray(quat_a, dtype=float).reshape(4))
    bx, by, bz, bw = (float(v) for v in np.asarray(quat_b, dtype=float).reshape(4))
    # relative rotation conj(b) * a; atan2 keeps full precision for small angles (acos does
    # not). Scalar arithmetic: the controller reports it on every update.
    w = ax * bx + ay * by + az * bz + aw * bw
    vx = bw * ax - aw * bx - (by * az - bz * ay)
    vy = bw * ay - aw * by - (bz * ax - bx * az)
    vz = bw * az - aw * bz - (bx * ay - by * ax)
    # both norms scale v and w alike, so they cancel in the angle
    return 2.0 * math.atan2(math.sqrt(vx * vx + vy * vy + vz * vz), abs(w))


def wrap_angle(angle: ArrayLike) -> NDArray[np.float64]:
    """Return angles wrapped to [-pi, pi) [rad] (any shape; a float for a float)."""
    return (np.asarray(angle, dtype=float) + math.pi) % (2.0 * math.pi) - math.pi


# -- unchecked, vectorised versions (hot loops of the planner and the reference) -----------
def quat_matrix_scalar(qx: float, qy: float, qz: float, qw: float
                       ) -> tuple[float, float, float, float, float, float, float, float, float]:
    """
    Return ``R`` of a quaternion (x, y, z, w) as 9 floats, row by row (normalised implicitly).

    Plain float arithmetic for the per-message paths (about 1 us; numpy's small-array calls
    cost more than the arithmetic): ``v_floor = R @ v_shell`` as :func:`quat_to_matrix`. A zero
    quaternion gives the identity (callers that must refuse it check the norm first).
    """
    n = qx * qx + qy * qy + qz * qz + qw * qw
    k = 2.0 / n if n > 0.0 else 0.0
    xx, yy, zz = qx * qx * k, qy * qy * k, qz * qz * k
    xy, xz, yz = qx * qy * k, qx * qz * k, qy * qz * k
    xw, yw, zw = qx * qw * k, qy * qw * k, qz * qw * k
    return (1.0 - yy - zz, xy - zw, xz + yw,
            xy + zw, 1.0 - xx - zz, yz - xw,
            xz - yw, yz + xw, 1.0 - xx - yy)


def quats_to_matrices(quat: NDArray[np.float64]) -> NDArray[np.float64]:
    """
    Return the rotation matrices of unit quaternions, broadcasting over leading axes.

    No validation (the caller guarantees finite unit quaternions); :func:`quat_to_matrix` is
    the checked version.

    Parameters
    ----------
    quat : ndarray, shape (..., 4)
        Unit quaternions (x, y, z, w).

    Returns
    -------
    ndarray, shape (..., 3, 3)

    """
    if quat.ndim == 1:  # one quaternion: scalar arithmetic is several times faster
        x, y, z, w = (float(v) for v in quat)
        return np.array([
            [1 - 2 * (y * y + z * z), 2 * (x * y - z * w), 2 * (x * z + y * w)],
            [2 * (x * y + z * w), 1 - 2 * (x * x + z * z), 2 * (y * z - x * w)],
            [2 * (x * z - y * w), 2 * (y * z + x * w), 1 - 2 * (x * x + y * y)]])
    # batches: scipy's compiled conversion is about 3 times faster (bench/bench_quaternions.py)
    flat = quat.reshape(-1, 4)
    if flat.shape[0] == 0:
        return np.empty(quat.shape[:-1] + (3, 3))
    return Rotation.from_quat(flat).as_matrix().reshape(quat.shape[:-1] + (3, 3))


def quats_multiply(a: NDArray[np.float64], b: NDArray[np.float64]) -> NDArray[np.float64]:
    """Return Hamilton products ``a * b`` (shape (..., 4), broadcasting; no validation)."""
    if a.ndim == 1 and b.ndim == 1:
        ax, ay, az, aw = (float(v) for v in a)
        bx, by, bz, bw = (float(v) for v in b)
        return np.array([aw * bx + bw * ax + ay * bz - az * by,
                         aw * by + bw * ay + az * bx - ax * bz,
                         aw * bz + bw * az + ax * by - ay * bx,
                         aw * bw - ax * bx - ay * by - az * bz])
    ax, ay, az, aw = a[..., 0], a[..., 1], a[..., 2], a[..., 3]
    bx, by, bz, bw = b[..., 0], b[..., 1], b[..., 2], b[..., 3]
    return np.stack([aw * bx + bw * ax + ay * bz - az * by,
                     aw * by + bw * ay + az * bx - ax * bz,
                     aw * bz + bw * az + ax * by - ay * bx,
                     aw * bw - ax * bx - ay * by - az * bz], axis=-1)


def quats_conjugate(quat: NDArray[np.float64]) -> NDArray[np.float64]:
    """Return the conjugates of quaternions (shape (..., 4); no validation)."""
    return quat * np.array([-1.0, -1.0, -1.0, 1.0])


def quats_from_rotvecs(rotvec: NDArray[np.float64]) -> NDArray[np.float64]:
    """
    Return the unit quaternions of rotation vectors (shape (..., 3) -> (..., 4)).

    scipy's ``Rotation.from_rotvec`` (faster than numpy arithmetic here, for one vector and for
    batches: bench/bench_quaternions.py; a series keeps tiny angles exact); w = cos(angle / 2).
    """
    v = np.asarray(rotvec, dtype=float)
    flat = v.reshape(-1, 3)
    if flat.shape[0] == 0:
        return np.empty(v.shape[:-1] + (4,))
    return Rotation.from_rotvec(flat).as_quat().reshape(v.shape[:-1] + (4,))


def quats_to_rotvecs(quat: NDArray[np.float64]) -> NDArray[np.float64]:
    """Return the rotation vectors (angle in [0, pi]) of unit quaternions (..., 4)."""
    q = np.where(quat[..., 3:4] < 0.0, -quat, quat)
    v = q[..., :3]
    s = np.linalg.norm(v, axis=-1)
    small = s < 1e-12
    scale = np.where(small, 2.0, 2.0 * np.arctan2(s, q[..., 3]) / np.where(small, 1.0, s))
    return v * scale[..., None]


def matrix_to_quat_unchecked(m: NDArray[np.float64]) -> NDArray[np.float64]:
    """Return the unit quaternion, w >= 0, of a rotation matrix (Shepperd; no validation)."""
    tr = m[0, 0] + m[1, 1] + m[2, 2]
    if tr > max(m[0, 0], m[1, 1], m[2, 2]):
        w = 0.5 * math.sqrt(max(1.0 + tr, 0.0))
        f = 0.25 / w
        q = np.array([(m[2, 1] - m[1, 2]) * f, (m[0, 2] - m[2, 0]) * f,
                      (m[1, 0] - m[0, 1]) * f, w])
    elif m[0, 0] >= m[1, 1] and m[0, 0] >= m[2, 2]:
        x = 0.5 * math.sqrt(max(1.0 + m[0, 0] - m[1, 1] - m[2, 2], 0.0))
        f = 0.25 / x
        q = np.array([x, (m[0, 1] + m[1, 0]) * f, (m[0, 2] + m[2, 0]) * f,
                      (m[2, 1] - m[1, 2]) * f])
    elif m[1, 1] >= m[2, 2]:
        y = 0.5 * math.sqrt(max(1.0 - m[0, 0] + m[1, 1] - m[2, 2], 0.0))
        f = 0.25 / y
        q = np.array([(m[0, 1] + m[1, 0]) * f, y, (m[1, 2] + m[2, 1]) * f,
                      (m[0, 2] - m[2, 0]) * f])
    else:
        z = 0.5 * math.sqrt(max(1.0 - m[0, 0] - m[1, 1] + m[2, 2], 0.0))
        f = 0.25 / z
        q = np.array([(m[0, 2] + m[2, 0]) * f, (m[1, 2] + m[2, 1]) * f, z,
                      (m[1, 0] - m[0, 1]) * f])
    q /= np.linalg.norm(q)
    return -q if q[3] < 0.0 else q


def quat_derivative(quat: ArrayLike, omega: ArrayLike) -> NDArray[np.float64]:
    """
    Return the quaternion rate for a world-axes angular velocity.

    Parameters
    ----------
    quat : array_like, shape (4,)
        Scalar-last quaternion.
    omega : array_like, shape (3,)
        Angular velocity in floor axes [rad/s].

    Returns
    -------
    ndarray, shape (4,)
        ``0.5 * (omega, 0) * quat`` [1/s].

    """
    x, y, z, w = _array('quat', quat, (4,))
    ox, oy, oz = _array('omega', omega, (3,))
    return 0.5 * np.array([w * ox + oy * z - oz * y,
                           w * oy + oz * x - ox * z,
                           w * oz + ox * y - oy * x,
                           -(ox * x + oy * y + oz * z)])


def pendulum_direction_shell(q: ArrayLike) -> NDArray[np.float64]:
    """
    Return the pendulum body axis (towards its COM) in the shell frame.

    ``d = R_y(q1) R_x(q2) (0, 0, -1) = (-sin q1 cos q2, sin q2, -cos q1 cos q2)``.
    """
    q1, q2 = _array('q', q, (2,))
    return np.array([-math.sin(q1) * math.cos(q2), math.sin(q2),
                     -math.cos(q1) * math.cos(q2)])


def pendulum_axis(quat: ArrayLike, q: ArrayLike) -> NDArray[np.float64]:
    """Return the pendulum body axis e_p (unit, towards the COM) in floor axes."""
    return quat_to_matrix(quat) @ pendulum_direction_shell(q)


def gimbal_axes(quat: ArrayLike, q1: float) -> NDArray[np.float64]:
    """
    Return the gimbal axes E = [a1 | a2] in floor axes, shape (3, 2).

    a1 = R_o e1, a2 = R_o e2(q1) with e1 = (0, 1, 0), e2 = (cos q1, 0, -sin q1) (shell frame).
    """
    rot = quat_to_matrix(quat)
    e2 = np.array([math.cos(q1), 0.0, -math.sin(q1)])
    return np.column_stack([rot[:, 1], rot @ e2])


def gimbal_from_direction(d_shell: ArrayLike) -> NDArray[np.float64]:
    """
    Return gimbal angles (q1, q2) [rad] that point the pendulum along ``d_shell``.

    Inverse of :func:`pendulum_direction_shell`: q2 = asin(d_y), q1 = atan2(-d_x, -d_z)
    (THESIS_NOTES Sec. 4); ``d_shell`` is normalised first.
    """
    d = _array('d_shell', d_shell, (3,))
    n = float(np.linalg.norm(d))
    if n < 1e-12:
        raise InvalidInputError('d_shell must be non-zero')
    d = d / n
    return np.array([math.atan2(-d[0], -d[2]), math.asin(max(-1.0, min(1.0, d[1])))])


def contact_coordinates(position: ArrayLike, quat: ArrayLike) -> NDArray[np.float64]:
    """
    Return the thesis's contact coordinates of a pose.

    Parameters
    ----------
    position : array_like, shape (2,)
        Shell centre (p_x, p_y) [m].
    quat : array_like, shape (4,)
        Shell orientation (x, y, z, w).

    Returns
    -------
    ndarray, shape (5,)
        (u_b, v_b, u_o, v_o, psi) [m, m, rad, rad, rad] with
        ``R_shell^T = R_y(u_o) R_x(v_o) R_z(psi)``, v_o in [-pi/2, pi/2].

    """
    p = _array('position', position, (2,))
    n = quat_to_matrix(quat).T
    v_o = math.asin(max(-1.0, min(1.0, -n[1, 2])))
    u_o = math.atan2(n[0, 2], n[2, 2])
    psi = math.atan2(n[1, 0], n[1, 1])
    return np.array([p[0], p[1], u_o, v_o, psi])


def contact_to_pose(coords: ArrayLike) -> tuple[NDArray[np.float64], NDArray[np.float64]]:
    """
    Return (position (2,), quaternion (4,)) from contact coordinates (u_b, v_b, u_o, v_o, psi).

    Inverse of :func:`contact_coordinates`.
    """
    c = _array('coords', coords, (5,))
    rot = (rot_y(c[2]) @ rot_x(c[3]) @ rot_z(c[4])).T
    return np.array([c[0], c[1]]), matrix_to_quat(rot)


def montana_rates(coords: ArrayLike, omega: ArrayLike, radius: float) -> NDArray[np.float64]:
    """
    Return the contact-coordinate rates of Montana's equations (2.2).

    Parameters
    ----------
    coords : array_like, shape (5,)
        (u_b, v_b, u_o, v_o, psi) [m, m, rad, rad, rad].
    omega : array_like, shape (3,)
        Shell angular velocity in floor axes [rad/s].
    radius : float
        Shell radius R [m].

    Returns
    -------
    ndarray, shape (5,)
        (u_b', v_b', u_o', v_o', psi') [m/s, m/s, rad/s, rad/s, rad/s].

    Raises
    ------
    InvalidInputError
        At the coordinate singularity cos(v_o) = 0.

    """
    c = _array('coords', coords, (5,))
    ox, oy, oz = _array('omega', omega, (3,))
    cv = math.cos(c[3])
    if abs(cv) < 1e-9:
        raise InvalidInputError('contact coordinates are singular at cos(v_o) = 0')
    sp, cp = math.sin(c[4]), math.cos(c[4])
    tv = math.sin(c[3]) / cv
    return np.array([radius * oy, -radius * ox, (-sp * ox - cp * oy) / cv, -cp * ox + sp * oy,
                     -sp * tv * ox - cp * tv * oy - oz])


def centre_velocity(omega: ArrayLike, radius: float) -> NDArray[np.float64]:
    """Return the shell centre velocity (3,) [m/s] of rolling without slip, omega x (R e_z)."""
    return centre_velocities(_array('omega', omega, (3,)), radius)


def centre_velocities(omega: NDArray[np.float64], radius: float) -> NDArray[np.float64]:
    """
    Return ``R (omega_y, -omega_x, 0)`` for angular velocities (..., 3) (unchecked).

    The centre velocity of rolling without slip, or with ``omega_dot`` its acceleration.
    """
    out = np.zeros(np.shape(omega))
    out[..., 0] = radius * omega[..., 1]
    out[..., 1] = -radius * omega[..., 0]
    return out


def thesis_state(x: ArrayLike) -> NDArray[np.float64]:
    """
    Return the thesis's 12-element state (Sec. 2.2.2) of a 13-element state.

    Parameters
    ----------
    x : array_like, shape (13,)
        State in the layout of ``core/model.py``.

    Returns
    -------
    ndarray, shape (12,)
        (u_b, v_b, u_o, v_o, psi, omega_x, omega_y, omega_z, q1, q2, q1_dot, q2_dot).

    """
    arr = _array('x', x, (13,))
    return np.concatenate([contact_coordinates(arr[0:2], arr[2:6]), arr[6:13]])


def state_from_thesis(z: ArrayLike) -> NDArray[np.float64]:
    """Return the 13-element state of a thesis state (inverse of :func:`thesis_state`)."""
    arr = _array('z', z, (12,))
    pos, quat = contact_to_pose(arr[0:5])
    return np.concatenate([pos, quat, arr[5:12]])
