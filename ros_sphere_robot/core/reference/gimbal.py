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
The gimbal angles of a reference from the pendulum's direction in the shell frame.

One implementation for every generator (the polyline swings, the smooth mode, the brake
reference of ``core/braking.py``): the shell-frame pendulum direction and its time
derivatives give the gimbal angles, rates and accelerations.

Conventions
-----------
``d = R_o^T e_p`` is the unit pendulum direction in the shell frame, (n, 3) arrays, with
``d = (-sin q1 cos q2, sin q2, -cos q1 cos q2)`` (``core/kinematics.py``); at rest the pendulum
hangs, ``d = R_o^T (-z)`` (:func:`hanging_direction`). Each ``d`` has two gimbal solutions:
``branch = +1`` (``cos q2 > 0``, ``q2 = asin(d_y)``) and ``branch = -1`` (``cos q2 < 0``,
``q2 = pi - asin(d_y)``); ``q2_offset`` is the multiple of 2 pi added to q2. q1 is returned
wrapped (``q1_raw``): the caller unwraps it (against a plan-time grid, or along dense
samples). The start state's ``q`` picks the branch and the multiples of 2 pi
(:func:`start_gimbal`).

Gimbal singularity: the 2-DOF gimbal is singular at ``cos q2 = 0`` (the pendulum axis along
the shell's first gimbal axis), where the rates grow as 1 / |cos q2|; :func:`gimbal_motion`
returns the signed ``cos q2`` for the margin checks of the generators
(``ReferenceOptions.min_gimbal_cos``).
"""

from __future__ import annotations

import math

import numpy as np
from numpy.typing import NDArray

from ros_sphere_robot.core.kinematics import gimbal_from_direction, quats_to_matrices
from ros_sphere_robot.core.model import SphereState

__all__ = ['hanging_direction', 'gimbal_angles', 'gimbal_motion', 'start_gimbal']

FloatArray = NDArray[np.float64]
_TWO_PI = 2.0 * math.pi


def hanging_direction(quat: FloatArray) -> FloatArray:
    """
    Return the shell-frame direction of the downward vertical, ``R^T (-z)``.

    Parameters
    ----------
    quat : ndarray, shape (4,)
        Unit shell orientation (x, y, z, w) (not checked).

    Returns
    -------
    ndarray, shape (3,)
        Where the hanging pendulum points, in shell axes.

    """
    return -quats_to_matrices(quat)[2]


def gimbal_angles(branch: float, q2_offset: float,
                  d: FloatArray) -> tuple[FloatArray, FloatArray]:
    """
    Return the gimbal angles of shell-frame pendulum directions.

    Parameters
    ----------
    branch : float
        +1: the ``cos q2 > 0`` branch; -1: the ``cos q2 < 0`` branch.
    q2_offset : float
        Multiple of 2 pi added to q2 [rad].
    d : ndarray, shape (n, 3)
        Unit pendulum directions in shell axes.

    Returns
    -------
    q1_raw : ndarray, shape (n,)
        q1 wrapped to (-pi, pi] (the caller unwraps it) [rad].
    q2 : ndarray, shape (n,)
        q2 [rad].

    """
    dx, dy, dz = d[:, 0], d[:, 1], d[:, 2]
    q1_raw = np.arctan2(-branch * dx, -branch * dz)
    # branch +1: q2 = asin(d_y) in (-pi/2, pi/2); branch -1: q2 = pi - asin(d_y) (no wrap)
    q2a = np.arctan2(np.clip(dy, -1.0, 1.0), np.sqrt(dx * dx + dz * dz))
    return q1_raw, (q2a if branch > 0.0 else math.pi - q2a) + q2_offset


def gimbal_motion(branch: float, q2_offset: float, d: FloatArray, d1: FloatArray,
                  d2: FloatArray
                  ) -> tuple[FloatArray, FloatArray, FloatArray, FloatArray, FloatArray]:
    """
    Return the gimbal angles and their derivatives from the pendulum's shell-frame direction.

    Parameters
    ----------
    branch, q2_offset : float
        As :func:`gimbal_angles`.
    d, d1, d2 : ndarray, shape (n, 3)
        Unit pendulum direction in shell axes and its first and second time derivatives
        [-, 1/s, 1/s^2].

    Returns
    -------
    q1_raw, q2 : ndarray, shape (n,)
        As :func:`gimbal_angles` [rad].
    q_dot : ndarray, shape (n, 2)
        Gimbal rates [rad/s].
    q_ddot : ndarray, shape (n, 2)
        Gimbal accelerations [rad/s^2].
    c2 : ndarray, shape (n,)
        Signed ``cos q2`` (its sign is ``branch``): the distance from the singularity [-].

    """
    dx, dy, dz = d[:, 0], d[:, 1], d[:, 2]
    q1_raw, q2 = gimbal_angles(branch, q2_offset, d)
    s2 = np.clip(dy, -1.0, 1.0)
    rho2 = dx * dx + dz * dz
    c2 = branch * np.sqrt(rho2)
    num = dz * d1[:, 0] - dx * d1[:, 2]
    q1_dot = num / rho2
    rho2_dot = 2.0 * (dx * d1[:, 0] + dz * d1[:, 2])
    num_dot = dz * d2[:, 0] - dx * d2[:, 2]
    q1_ddot = (num_dot * rho2 - num * rho2_dot) / (rho2 * rho2)
    q2_dot = d1[:, 1] / c2
    q2_ddot = (d2[:, 1] + s2 * q2_dot * q2_dot) / c2
    return q1_raw, q2, np.column_stack([q1_dot, q2_dot]), np.column_stack([q1_ddot, q2_ddot]), c2


def start_gimbal(state: SphereState) -> tuple[FloatArray, float, float]:
    """
    Return the hanging gimbal angles at the start orientation nearest the start state's q.

    Parameters
    ----------
    state : SphereState
        Start: its orientation (the pendulum is taken to hang) and its ``q``, which picks the
        gimbal branch and the multiples of 2 pi.

    Returns
    -------
    q : ndarray, shape (2,)
        Gimbal angles of the hanging pendulum [rad].
    branch : float
        +1 or -1 (see :func:`gimbal_angles`).
    q2_offset : float
        Multiple of 2 pi added to q2 [rad].

    """
    q1a, q2a = (float(v) for v in gimbal_from_direction(hanging_direction(state.quaternion)))
    options = []
    for branch, q1b, q2b in ((1.0, q1a, q2a), (-1.0, q1a + math.pi, math.pi - q2a)):
        cand = np.array([q1b + _TWO_PI * round((state.q[0] - q1b) / _TWO_PI),
                         q2b + _TWO_PI * round((state.q[1] - q2b) / _TWO_PI)])
        options.append((float(np.linalg.norm(cand - state.q)), cand, branch,
                        float(cand[1] - q2b)))
    _, q, branch, q2_offset = min(options, key=lambda item: item[0])
    return q, branch, q2_offset
