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
One rest-to-rest swing of a hoop-pendulum plan, rolled by the robot along a straight line.

Method (THESIS_NOTES Sec. 4)
----------------------------
A straight segment is planned for the reduced hoop-pendulum (``core/reduced.py``) by the
geometric-phase planner (``core/planner/``) as one or several rest-to-rest swings; the hoop
plan ``theta(t), phi(t)`` of a swing is mapped to the robot:

* travel direction ``t = (cos a, sin a, 0)`` (heading ``a``), rolling axis ``n = z x t``;
* centre ``p = p_k + R phi t``; ``omega = n phi_dot``; ``omega_dot = n phi_ddot``;
* orientation ``R_o = Rot(n, phi) R_k`` (exact, from the orientation ``R_k`` at the vertex);
* pendulum axis ``e_p = -cos(theta) z - sin(theta) t``, its shell-frame direction
  ``d = R_o^T e_p = R_k^T Rot(n, psi) (-z)`` with the relative angle ``psi = theta - phi``,
  and ``d = (-sin q1 cos q2, sin q2, -cos q1 cos q2)`` gives ``q`` (``core/reference/gimbal.py``;
  q1 unwrapped, the gimbal branch fixed by the start state). ``q_dot`` and ``q_ddot`` are the
  analytic derivatives (``d_dot = psi_dot R_k^T (n x e)``,
  ``d_ddot = psi_ddot R_k^T (n x e) - psi_dot^2 d``).

Conventions
-----------
Floor frame REP 103, SI units, quaternions (x, y, z, w) shell -> floor, ``omega`` in floor
axes. ``tl`` is the local time [s] from the start of the swing; past ``plan.duration`` the
plan holds ``phi_end`` (rest at the end of the swing). :func:`build_swing` checks the gimbal
on a grid of ``ReferenceOptions.grid_points`` samples (refined until q1 moves less than pi / 2
per cell, so that it unwraps) and raises
:class:`~ros_sphere_robot.core.errors.GimbalSingularityError` where ``|cos q2|`` would fall
below ``ReferenceOptions.min_gimbal_cos``.
"""

from __future__ import annotations

from dataclasses import dataclass, field
import math

import numpy as np
from numpy.typing import NDArray

from ros_sphere_robot.core.errors import GimbalSingularityError
from ros_sphere_robot.core.kinematics import quats_multiply, quats_to_matrices, wrap_angle
from ros_sphere_robot.core.planner import RestToRestPlan
from ros_sphere_robot.core.reference.gimbal import gimbal_motion
from ros_sphere_robot.core.reference.options import ReferenceOptions

__all__ = ['Swing', 'swing_kinematics', 'swing_state', 'swing_q', 'build_swing']

FloatArray = NDArray[np.float64]
_Z = np.array([0.0, 0.0, 1.0])
_TWO_PI = 2.0 * math.pi


@dataclass(frozen=True)
class Swing:
    """
    One rest-to-rest swing along a straight segment, placed on a trajectory's timeline.

    Built by :func:`build_swing` (which checks the gimbal and unwraps q1 on ``grid_t``);
    evaluated by :func:`swing_state`. Frozen: a swing is moved on the timeline with
    ``dataclasses.replace(sw, t0=...)``.
    """

    t0: float
    plan: RestToRestPlan
    segment: int
    phi0: float            # rolling angle done by earlier swings of the segment [rad]
    start_xy: FloatArray   # vertex at which the segment starts [m]
    quat0: FloatArray      # orientation at the start of the segment
    t_vec: FloatArray      # travel direction (3,)
    n_vec: FloatArray      # rolling axis z x t (3,)
    u_sh: FloatArray       # R_k^T t (shell frame)
    w_sh: FloatArray       # R_k^T z (shell frame)
    branch: float          # +1: cos q2 > 0 branch, -1: cos q2 < 0 branch
    q2_offset: float       # multiple of 2 pi added to q2
    grid_t: FloatArray = field(repr=False)   # local times of the q1 unwrapping grid
    grid_q1: FloatArray = field(repr=False)  # unwrapped q1 on the grid

    @property
    def t1(self) -> float:
        """End time of the swing on the timeline [s]."""
        return self.t0 + self.plan.duration


def swing_kinematics(sw: Swing, tl: FloatArray,
                     radius: float) -> tuple[FloatArray, ...]:
    """
    Return the motion of swing ``sw`` and its pendulum's shell-frame direction.

    Parameters
    ----------
    sw : Swing
        The swing.
    tl : ndarray, shape (n,)
        Local times from the start of the swing, >= 0 [s].
    radius : float
        Shell radius R [m].

    Returns
    -------
    tuple of ndarray
        Position (n, 2) [m], quaternion (n, 4), omega and omega_dot (n, 3) [rad/s, rad/s^2],
        and the pendulum direction ``d`` in shell axes with its first and second time
        derivatives (n, 3) each.

    """
    smp = sw.plan.sample(tl)
    phi = sw.phi0 + smp.phi
    psi = smp.theta - phi
    psi1 = smp.theta_dot - smp.phi_dot
    psi2 = smp.theta_ddot - smp.phi_ddot
    pos = sw.start_xy[None, :] + (radius * phi)[:, None] * sw.t_vec[None, :2]
    half = 0.5 * phi
    qn = np.column_stack([np.sin(half)[:, None] * sw.n_vec[None, :], np.cos(half)])
    quat = quats_multiply(qn, sw.quat0[None, :])
    omega = smp.phi_dot[:, None] * sw.n_vec[None, :]
    omega_dot = smp.phi_ddot[:, None] * sw.n_vec[None, :]
    sp, cp = np.sin(psi)[:, None], np.cos(psi)[:, None]
    d = -sp * sw.u_sh - cp * sw.w_sh           # R_k^T Rot(n, psi) (-z)
    nxe = -cp * sw.u_sh + sp * sw.w_sh         # R_k^T (n x e)
    d1 = psi1[:, None] * nxe
    d2 = psi2[:, None] * nxe - (psi1 * psi1)[:, None] * d
    return pos, quat, omega, omega_dot, d, d1, d2


def swing_state(sw: Swing, tl: FloatArray, radius: float) -> tuple[FloatArray, ...]:
    """
    Return the reference state of swing ``sw`` at local times ``tl`` (q1 unwrapped).

    Parameters
    ----------
    sw, tl, radius
        As :func:`swing_kinematics`.

    Returns
    -------
    tuple of ndarray
        Position (n, 2), quaternion (n, 4), omega and omega_dot (n, 3), q, q_dot and q_ddot
        (n, 2); q1 is unwrapped against the swing's plan-time grid.

    """
    pos, quat, omega, omega_dot, d, d1, d2 = swing_kinematics(sw, tl, radius)
    q1_raw, q2, q_dot, q_ddot, _ = gimbal_motion(sw.branch, sw.q2_offset, d, d1, d2)
    # unwrap q1 against the plan-time grid (fine enough: |dq1| < pi/2 per cell)
    idx = np.clip(np.rint(tl / sw.plan.duration * (sw.grid_t.size - 1)).astype(int), 0,
                  sw.grid_t.size - 1)
    ref = sw.grid_q1[idx]
    q = np.column_stack([ref + wrap_angle(q1_raw - ref), q2])
    return pos, quat, omega, omega_dot, q, q_dot, q_ddot


def swing_q(sw: Swing, tl: FloatArray, radius: float) -> FloatArray:
    """Return the gimbal angles q (n, 2) of :func:`swing_state` [rad]."""
    return swing_state(sw, tl, radius)[4]


def build_swing(t0: float, plan: RestToRestPlan, segment: int, phi0: float, xy: FloatArray,
                quat0: FloatArray, heading: float, branch: float, q2_offset: float,
                q1_start: float, radius: float, options: ReferenceOptions,
                length: float) -> Swing:
    """
    Build a swing of a straight segment, with its gimbal checked and q1 unwrapped.

    Parameters
    ----------
    t0 : float
        Start time of the swing on the timeline [s].
    plan : RestToRestPlan
        Hoop-pendulum plan of the swing.
    segment : int
        Index of the polyline segment the swing belongs to.
    phi0 : float
        Rolling angle done by earlier swings of the segment [rad].
    xy : ndarray, shape (2,)
        Vertex at which the segment starts [m].
    quat0 : ndarray, shape (4,)
        Orientation at that vertex (x, y, z, w).
    heading : float
        Heading of the segment [rad].
    branch, q2_offset : float
        Gimbal branch and multiple of 2 pi of q2 (see ``core/reference/gimbal.py``).
    q1_start : float
        q1 at the start of the swing (picks its multiple of 2 pi) [rad].
    radius : float
        Shell radius R [m].
    options : ReferenceOptions
        ``grid_points``, ``min_gimbal_cos`` and ``max_gimbal_rate_rad_s`` are used.
    length : float
        Length of the segment, for the message [m].

    Returns
    -------
    Swing
        With the unwrapped q1 on its grid.

    Raises
    ------
    GimbalSingularityError
        ``|cos q2|`` would fall below ``options.min_gimbal_cos`` during the swing, or the
        gimbal rate exceed ``options.max_gimbal_rate_rad_s``.

    """
    t_vec = np.array([math.cos(heading), math.sin(heading), 0.0])
    n_vec = np.array([-t_vec[1], t_vec[0], 0.0])  # z x t
    rot_t = quats_to_matrices(quat0).T

    def make(grid_t: FloatArray, grid_q1: FloatArray) -> Swing:
        return Swing(t0=t0, plan=plan, segment=segment, phi0=phi0, start_xy=xy, quat0=quat0,
                     t_vec=t_vec, n_vec=n_vec, u_sh=rot_t @ t_vec, w_sh=rot_t @ _Z,
                     branch=branch, q2_offset=q2_offset, grid_t=grid_t, grid_q1=grid_q1)

    m = options.grid_points
    while True:
        gt = np.linspace(0.0, plan.duration, m)
        probe = make(gt, np.zeros(m))
        _, _, _, _, d, d1, d2 = swing_kinematics(probe, gt, radius)
        q1_raw, _, q_dot, _, c2 = gimbal_motion(branch, q2_offset, d, d1, d2)
        worst = int(np.argmin(np.abs(c2)))
        if abs(c2[worst]) < options.min_gimbal_cos:
            raise GimbalSingularityError(
                f'segment {segment} (heading {math.degrees(heading):.1f} deg, length '
                f'{length:.3g} m) would bring the pendulum gimbal to |cos q2| = '
                f'{abs(c2[worst]):.3g} < min_gimbal_cos = {options.min_gimbal_cos:g} '
                f'(near its singularity q2 = +-90 deg) {gt[worst]:.3g} s into a swing')
        rate_limit = options.max_gimbal_rate_rad_s
        if rate_limit > 0.0 and q_dot.size:
            fast = int(np.argmax(np.max(np.abs(q_dot), axis=1)))
            rate = float(np.max(np.abs(q_dot[fast])))
            if rate > rate_limit:
                raise GimbalSingularityError(
                    f'segment {segment} (heading {math.degrees(heading):.1f} deg, length '
                    f'{length:.3g} m) would need a gimbal rate of {rate:.3g} rad/s > '
                    f'max_gimbal_rate_rad_s = {rate_limit:g} at |cos q2| = '
                    f'{abs(c2[fast]):.3g} (near the singularity q2 = +-90 deg) '
                    f'{gt[fast]:.3g} s into a swing')
        steps = np.abs(wrap_angle(np.diff(q1_raw)))
        if steps.size == 0 or float(steps.max()) < 0.5 * math.pi or m > 100000:
            break
        m = 2 * m - 1
    q1 = np.unwrap(q1_raw)
    q1 += _TWO_PI * round((q1_start - q1[0]) / _TWO_PI)
    return make(gt, q1)
