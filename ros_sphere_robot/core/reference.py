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
Full 3-D references of the robot along a contact path (THESIS_NOTES Secs. 4 and 5).

Method
------
A contact path is a polyline rolled **with rest at every vertex**: at rest the hanging pendulum
is compatible with any new rolling direction, so the 3-D motion is exact (THESIS_NOTES Sec. 4;
rolling through curves is not). Each straight segment of length ``L`` is planned for the
reduced hoop-pendulum as ``phi_des = L / R`` by the geometric-phase planner under
:class:`~ros_sphere_robot.core.planner.PlanLimits` (one or several rest-to-rest swings), and the
hoop plan ``theta(t), phi(t)`` is mapped to the robot:

* travel direction ``t = (cos a, sin a, 0)`` (heading ``a``), rolling axis ``n = z x t``;
* centre ``p = p_k + R phi t``; ``omega = n phi_dot``; ``omega_dot = n phi_ddot``;
* orientation ``R_o = Rot(n, phi) R_k`` (exact, from the orientation ``R_k`` at the vertex);
* pendulum axis ``e_p = -cos(theta) z - sin(theta) t``, its shell-frame direction
  ``d = R_o^T e_p = R_k^T Rot(n, psi) (-z)`` with the relative angle ``psi = theta - phi``,
  and ``d = (-sin q1 cos q2, sin q2, -cos q1 cos q2)`` gives ``q`` (q1 unwrapped, the gimbal
  branch fixed by the start state). ``q_dot`` and ``q_ddot`` are the analytic derivatives
  (``d_dot = psi_dot R_k^T (n x e)``, ``d_ddot = psi_ddot R_k^T (n x e) - psi_dot^2 d``);
* feedforward torques from the full model's pendulum rows (``core/dynamics.py``)
  ``tau = H_po omega_dot + H_pp q_ddot + h_p``, and the residual of the shell rows
  ``r = H_oo omega_dot + H_op q_ddot + h_o`` (~0 on straight segments: the motion is exact).

Conventions
-----------
Floor frame REP 103, SI units, quaternions (x, y, z, w) shell -> floor, ``omega`` in floor
axes, state layout of ``core/model.py``. Time ``t`` [s] runs from 0 at the start of the
trajectory (nodes add their own stamp). Before 0 and after ``duration`` the reference holds
rest (zero velocities and accelerations, the static torque). Positions, orientations,
velocities and ``q``, ``q_dot`` are continuous; ``omega_dot``, ``q_ddot`` and ``tau_ff`` jump at
the start and end of every swing (the planner's ``theta_ddot`` is non-zero at rest ends, as in
the minimum-effort solution).

Gimbal singularity: the 2-DOF gimbal is singular at ``cos q2 = 0`` (pendulum axis along the
shell's first gimbal axis). A straight segment rolls ``d`` along a great circle of the shell
frame, so a long segment in an unlucky direction passes near it (limit
``ReferenceOptions.min_gimbal_cos``). :func:`plan_polyline` then replaces the segment by a
zigzag through the same end points (``auto_tack``), or raises
:class:`~ros_sphere_robot.core.errors.UnreachableError`; :func:`plan_to_pose` (where a zigzag
would change the final orientation) tries the next candidate polyline instead. A start at
rest inside the margin gets an escape leg first (``_escape_vertex``: 1-2 cm that tilt the
gimbal axis away from the vertical, the pendulum never nearer to it than at the start); only
a start nearer than ``_ESCAPE_FLOOR`` of the margin is refused.

Bounded work: :func:`plan_polyline` and :func:`plan_to_pose` take a
:class:`~ros_sphere_robot.core.budget.WorkBudget`; its deadline is checked before every
straight leg (and every zigzag tried), the pose-goal solver spends one unit per residual
evaluation, so a caller (a node's executor callback) is blocked for a bounded time whatever
the goal; a budget used up raises
:class:`~ros_sphere_robot.core.budget.BudgetExceededError`.

Sampled references: :class:`SampledTrajectory` rebuilds a reference from fixed-rate samples
(the trajectory messages) by Hermite interpolation, with the jumps at swing ends handled.
:func:`plan_smooth` is an APPROXIMATE mode that rolls through rounded corners without stopping
(not exact: its shell residual is reported).
"""

from __future__ import annotations

import dataclasses
from dataclasses import dataclass, field
import math
from typing import Protocol, Sequence

import numpy as np
from numpy.typing import ArrayLike, NDArray

from ros_sphere_robot.core.budget import BudgetExceededError, WorkBudget
from ros_sphere_robot.core.dynamics import CompiledDynamics
from ros_sphere_robot.core.errors import (InvalidInputError, PathError, SphereRobotError,
                                          UnreachableError)
from ros_sphere_robot.core.kinematics import (centre_velocities, gimbal_from_direction,
                                              quats_conjugate, quats_from_rotvecs,
                                              quats_multiply, quats_to_matrices,
                                              quats_to_rotvecs, wrap_angle)
from ros_sphere_robot.core.model import SphereParams, SphereState
from ros_sphere_robot.core.orientation import (pose_goal_candidates, PoseGoalOptions,
                                               unit_quaternion)
from ros_sphere_robot.core.parameters import check_fields, param
from ros_sphere_robot.core.paths import polyline_segments
from ros_sphere_robot.core.planner import (GeometricPhasePlanner, PlanLimits, RestToRestPlan,
                                           SWING_SHAPES)
from ros_sphere_robot.core.reduced import HoopPendulum

__all__ = ['ReferenceOptions', 'ReferenceSample', 'ReferenceArrays', 'ReferenceSource',
           'Trajectory', 'SampledTrajectory', 'plan_polyline', 'plan_to_pose', 'SmoothOptions',
           'plan_smooth', 'sample_times', 'warm_up']

FloatArray = NDArray[np.float64]
_Z = np.array([0.0, 0.0, 1.0])
_TWO_PI = 2.0 * math.pi
_POSE_ATTEMPTS = 4  # multistart rounds (new seeds) of plan_to_pose before giving up
_REST_EPS = 1e-9  # rad/s: a sample with |omega| and |q_dot| below this is at rest
_TIME_EPS = 1e-9  # s: times this close to a swing start or end are taken to be on it


@dataclass(frozen=True)
class ReferenceOptions:
    """
    Options of the reference generator (ROS parameters of the trajectory generator).

    Attributes
    ----------
    min_gimbal_cos : float
        Smallest ``|cos q2|`` a planned motion may reach; segments passing nearer the gimbal
        singularity are rejected [-].
    dwell_s : float
        Extra rest at every interior vertex [s].
    grid_points : int
        Samples per swing used to check the gimbal and unwrap q1 at plan time [-].
    auto_tack : bool
        Replace a segment that would pass near the gimbal singularity by a zigzag of legs
        through the same end points (like a sailing boat tacking: off the bad direction the
        pendulum's path in the shell frame stays clear of the singularity) [-].
    tack_angles_deg : tuple of float
        Angles of the zigzag legs from the straight line, tried in order [deg].
    max_tack_legs : int
        Most legs of a zigzag (2, 4, ... are tried) [-].
    time_quantum_s : float
        Swing durations are rounded up to a multiple of this (re-planned; a slower swing
        stays within the limits), so that every swing starts and ends on the sample grid of
        a fixed-rate consumer (200 Hz messages, 1 kHz control) and no torque jump falls
        inside a sample or hold interval [s]; 0 keeps the planner's durations.
    swing_shape : str
        Swing of the hoop-pendulum plans when no planner is given: ``'optimised'`` (default,
        the minimum-effort odd swing, within 0.2 % of the optimal control's effort up to 70 %
        of the reach) or ``'beta44'`` (the thesis's B(4, 4) swing); see
        :mod:`ros_sphere_robot.core.planner` [-].

    """

    min_gimbal_cos: float = param(0.1, unit='', low=1e-4, high=0.9,
                                  description='Smallest |cos q2| allowed along a reference '
                                              '(distance from the gimbal singularity).')
    dwell_s: float = param(0.0, unit='s', low=0.0, high=60.0,
                           description='Extra rest at every interior vertex.')
    grid_points: int = param(129, unit='-', low=9, high=100000,
                             description='Samples per swing for the gimbal check and the q1 '
                                         'unwrapping at plan time.')
    auto_tack: bool = param(True, unit='-',
                            description='Replace a segment the gimbal cannot roll by a zigzag '
                                        'of legs through the same end points.')
    tack_angles_deg: tuple[float, ...] = param((25.0, 40.0, 55.0), unit='deg', low=1.0,
                                               high=80.0,
                                               description='Angles from the straight line '
                                                           'tried for the zigzag legs.')
    max_tack_legs: int = param(4, unit='-', low=2, high=64,
                               description='Most legs a zigzag may use (even).')
    time_quantum_s: float = param(0.005, unit='s', low=0.0, high=1.0,
                                  description='Swing durations are rounded up to a multiple '
                                              'of this (aligns swing ends with fixed-rate '
                                              'sampling); 0: off.')
    swing_shape: str = param('optimised', unit='-', choices=SWING_SHAPES,
                             description="Swing of the plans: 'optimised' (minimum-effort odd "
                                         "swing) or 'beta44' (the thesis's B(4,4) swing).")

    def __post_init__(self) -> None:
        check_fields(self)


@dataclass(frozen=True)
class ReferenceSample:
    """
    The reference at one time.

    Attributes
    ----------
    t : float
        Time from the start of the trajectory [s].
    position : ndarray, shape (2,)
        Shell centre (x, y) [m].
    quaternion : ndarray, shape (4,)
        Shell orientation (x, y, z, w).
    omega, omega_dot : ndarray, shape (3,)
        Shell angular velocity [rad/s] and acceleration [rad/s^2], floor axes.
    q, q_dot, q_ddot : ndarray, shape (2,)
        Gimbal angles [rad], rates [rad/s], accelerations [rad/s^2].
    tau_ff : ndarray, shape (2,)
        Feedforward gimbal torques (tau1, tau2) [N m].
    residual : ndarray, shape (3,)
        Residual of the shell equations (moment about the contact point) [N m]; ~0 for an
        exactly feasible motion.
    segment : int
        Index of the polyline segment (0 before the start, the last after the end).

    """

    t: float
    position: FloatArray
    quaternion: FloatArray
    omega: FloatArray
    omega_dot: FloatArray
    q: FloatArray
    q_dot: FloatArray
    q_ddot: FloatArray
    tau_ff: FloatArray
    residual: FloatArray
    segment: int

    def state_array(self) -> FloatArray:
        """Return the 13-element reference state (layout in ``core/model.py``)."""
        return np.concatenate([self.position, self.quaternion, self.omega, self.q, self.q_dot])

    def to_state(self) -> SphereState:
        """Return the reference state as a :class:`SphereState`."""
        return SphereState.from_array(self.state_array())


@dataclass(frozen=True)
class ReferenceArrays:
    """
    References at ``n`` times (the vectorised form of :class:`ReferenceSample`).

    Attributes
    ----------
    t : ndarray, shape (n,)
        Times [s].
    position : ndarray, shape (n, 2)
    quaternion : ndarray, shape (n, 4)
    omega, omega_dot : ndarray, shape (n, 3)
    q, q_dot, q_ddot, tau_ff : ndarray, shape (n, 2)
    residual : ndarray, shape (n, 3)
    segment : ndarray of int, shape (n,)
        As the fields of :class:`ReferenceSample`.

    """

    t: FloatArray
    position: FloatArray
    quaternion: FloatArray
    omega: FloatArray
    omega_dot: FloatArray
    q: FloatArray
    q_dot: FloatArray
    q_ddot: FloatArray
    tau_ff: FloatArray
    residual: FloatArray
    segment: NDArray[np.int64]

    def __len__(self) -> int:
        return int(self.t.shape[0])

    def at(self, i: int) -> ReferenceSample:
        """Return sample ``i`` as a :class:`ReferenceSample`."""
        return ReferenceSample(t=float(self.t[i]), position=self.position[i].copy(),
                               quaternion=self.quaternion[i].copy(),
                               omega=self.omega[i].copy(), omega_dot=self.omega_dot[i].copy(),
                               q=self.q[i].copy(), q_dot=self.q_dot[i].copy(),
                               q_ddot=self.q_ddot[i].copy(), tau_ff=self.tau_ff[i].copy(),
                               residual=self.residual[i].copy(), segment=int(self.segment[i]))

    def states(self) -> FloatArray:
        """Return the reference states, shape (n, 13) (layout in ``core/model.py``)."""
        return np.concatenate([self.position, self.quaternion, self.omega, self.q, self.q_dot],
                              axis=1)


class ReferenceSource(Protocol):
    """What a controller needs from a reference (Trajectory, SampledTrajectory)."""

    @property
    def duration(self) -> float:
        """Duration [s]; the reference holds rest after it."""

    @property
    def segment_boundaries(self) -> FloatArray:
        """Start times of the segments and the end time, shape (K + 1,) [s]."""

    def sample(self, t: float) -> ReferenceSample:
        """Return the reference at time ``t`` [s]."""

    def sample_many(self, ts: ArrayLike) -> ReferenceArrays:
        """Return the references at times ``ts`` [s]."""


# ----------------------------------------------------------------------------- helpers
def _hanging_direction(quat: FloatArray) -> FloatArray:
    """Shell-frame direction of the downward vertical, R^T (-z)."""
    return -quats_to_matrices(quat)[2]


@dataclass(frozen=True)
class _Swing:
    """One rest-to-rest swing along a straight segment (internal)."""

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
        return self.t0 + self.plan.duration


def _gimbal_angles(branch: float, q2_offset: float,
                   d: FloatArray) -> tuple[FloatArray, FloatArray]:
    """Gimbal angles (q1 not unwrapped, q2) from shell-frame pendulum directions (n, 3)."""
    dx, dy, dz = d[:, 0], d[:, 1], d[:, 2]
    q1_raw = np.arctan2(-branch * dx, -branch * dz)
    # branch +1: q2 = asin(d_y) in (-pi/2, pi/2); branch -1: q2 = pi - asin(d_y) (no wrap)
    q2a = np.arctan2(np.clip(dy, -1.0, 1.0), np.sqrt(dx * dx + dz * dz))
    return q1_raw, (q2a if branch > 0.0 else math.pi - q2a) + q2_offset


def _gimbal(branch: float, q2_offset: float, d: FloatArray, d1: FloatArray,
            d2: FloatArray) -> tuple[FloatArray, FloatArray, FloatArray, FloatArray, FloatArray]:
    """Gimbal angles and derivatives from the shell-frame pendulum direction (n, 3) arrays."""
    dx, dy, dz = d[:, 0], d[:, 1], d[:, 2]
    q1_raw, q2 = _gimbal_angles(branch, q2_offset, d)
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


def _swing_kinematics(sw: _Swing, tl: FloatArray,
                      radius: float) -> tuple[FloatArray, ...]:
    """Position, quaternion, omega, omega_dot, d, d_dot, d_ddot at local times ``tl``."""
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


def _swing_state(sw: _Swing, tl: FloatArray, radius: float) -> tuple[FloatArray, ...]:
    """Position, quaternion, omega, omega_dot, q, q_dot, q_ddot at local times ``tl``."""
    pos, quat, omega, omega_dot, d, d1, d2 = _swing_kinematics(sw, tl, radius)
    q1_raw, q2, q_dot, q_ddot, _ = _gimbal(sw.branch, sw.q2_offset, d, d1, d2)
    # unwrap q1 against the plan-time grid (fine enough: |dq1| < pi/2 per cell)
    idx = np.clip(np.rint(tl / sw.plan.duration * (sw.grid_t.size - 1)).astype(int), 0,
                  sw.grid_t.size - 1)
    ref = sw.grid_q1[idx]
    q = np.column_stack([ref + wrap_angle(q1_raw - ref), q2])
    return pos, quat, omega, omega_dot, q, q_dot, q_ddot


def _swing_q(sw: _Swing, tl: FloatArray, radius: float) -> FloatArray:
    return _swing_state(sw, tl, radius)[4]


# ----------------------------------------------------------------------------- trajectory
def sample_times(duration: float, rate_hz: float) -> NDArray[np.float64]:
    """
    Return sample times ``0, 1/rate, ...`` up to and including ``duration`` [s].

    Parameters
    ----------
    duration : float
        Trajectory duration [s], >= 0.
    rate_hz : float
        Sampling rate [Hz], > 0.

    Returns
    -------
    ndarray, shape (K,)
        Increasing times; the last one is exactly ``duration`` (the rest at the end).

    Raises
    ------
    InvalidInputError
        Negative or non-finite duration, non-positive rate.

    """
    if not (np.isfinite(duration) and duration >= 0.0):
        raise InvalidInputError(f'duration must be finite and >= 0, got {duration!r}')
    if not (np.isfinite(rate_hz) and rate_hz > 0.0):
        raise InvalidInputError(f'rate_hz must be positive, got {rate_hz!r}')
    n = int(np.floor(duration * rate_hz + 1e-9))
    ts = np.arange(n + 1) / rate_hz
    if duration - ts[-1] > 1e-9:
        ts = np.append(ts, duration)
    else:
        ts[-1] = duration  # within rounding of the grid: the end itself
    return ts


class Trajectory:
    """
    Analytic 3-D reference along a polyline with rest at the vertices.

    Build it with :func:`plan_polyline` or :func:`plan_to_pose`.

    Attributes
    ----------
    duration : float
        Total duration [s] (time starts at 0).
    segment_boundaries : ndarray, shape (K + 1,)
        Start time of each segment, then the end time [s].
    vertices : ndarray, shape (K + 1, 2)
        Polyline vertices, the start first [m].
    vertex_quaternions : ndarray, shape (K + 1, 4)
        Shell orientation at each vertex (x, y, z, w).
    params : SphereParams
        Model the torques were computed with.

    """

    def __init__(self, params: SphereParams, vertices: FloatArray, vertex_quaternions: FloatArray,
                 swings: Sequence[_Swing], segment_boundaries: FloatArray, start_q: FloatArray,
                 end_q: FloatArray) -> None:
        self.params = params
        self.vertices = vertices
        self.vertex_quaternions = vertex_quaternions
        self._swings = list(swings)
        self.segment_boundaries = segment_boundaries
        self.duration = float(segment_boundaries[-1])
        self._starts = np.array([sw.t0 for sw in self._swings])
        self._start_q = start_q
        self._end_q = end_q
        self._model = CompiledDynamics(params)
        self._rest_tau = [self._static_torque(vertices[0], vertex_quaternions[0], start_q),
                          self._static_torque(vertices[-1], vertex_quaternions[-1], end_q)]

    @property
    def n_segments(self) -> int:
        """Return the number of straight segments."""
        return int(self.vertices.shape[0] - 1)

    @property
    def n_swings(self) -> int:
        """Return the number of rest-to-rest swings (a segment may be split into several)."""
        return len(self._swings)

    @property
    def plans(self) -> tuple[RestToRestPlan, ...]:
        """Return the hoop-pendulum plan of every swing, in order (shape, cost, duration)."""
        return tuple(sw.plan for sw in self._swings)

    def _static_torque(self, xy: FloatArray, quat: FloatArray,
                       q: FloatArray) -> tuple[FloatArray, FloatArray]:
        x = np.concatenate([xy, quat, np.zeros(3), q, np.zeros(2)])
        H, h = self._model.blocks(x)
        return h[3:].copy(), h[:3].copy()

    def _rest(self, ts: FloatArray, end: bool) -> ReferenceArrays:
        n = ts.shape[0]
        k = -1 if end else 0
        q = self._end_q if end else self._start_q
        tau, res = self._rest_tau[1 if end else 0]
        z2, z3 = np.zeros((n, 2)), np.zeros((n, 3))
        seg = max(self.n_segments - 1, 0) if end else 0
        return ReferenceArrays(
            t=ts.copy(), position=np.tile(self.vertices[k], (n, 1)),
            quaternion=np.tile(self.vertex_quaternions[k], (n, 1)), omega=z3, omega_dot=z3.copy(),
            q=np.tile(q, (n, 1)), q_dot=z2, q_ddot=z2.copy(), tau_ff=np.tile(tau, (n, 1)),
            residual=np.tile(res, (n, 1)), segment=np.full(n, seg, dtype=np.int64))

    def _swing_arrays(self, sw: _Swing, ts: FloatArray, tl: FloatArray) -> ReferenceArrays:
        """Evaluate swing ``sw`` at local times ``tl`` (stamped ``ts``; rest beyond [0, T])."""
        pos, quat, omega, omega_dot, q, q_dot, q_ddot = _swing_state(sw, tl,
                                                                     self.params.shell_radius)
        n = ts.shape[0]
        states = np.ascontiguousarray(np.concatenate([pos, quat, omega, q, q_dot], axis=1))
        Hs = np.empty((n, 5, 5))
        hs = np.empty((n, 5))
        blocks_into = self._model.blocks_into
        for i in range(n):
            blocks_into(states[i], Hs[i], hs[i])
        out = np.einsum('nij,nj->ni', Hs, np.concatenate([omega_dot, q_ddot], axis=1)) + hs
        res = out[:, :3]
        tau = out[:, 3:]
        return ReferenceArrays(t=ts.copy(), position=pos, quaternion=quat, omega=omega,
                               omega_dot=omega_dot, q=q, q_dot=q_dot, q_ddot=q_ddot, tau_ff=tau,
                               residual=res, segment=np.full(n, sw.segment, dtype=np.int64))

    def sample_many(self, ts: ArrayLike, side: str = 'right') -> ReferenceArrays:
        """
        Return the references at times ``ts`` (vectorised).

        Parameters
        ----------
        ts : array_like, shape (n,)
            Times from the start [s] (any order; rest is held outside ``[0, duration]``).
        side : {'right', 'left'}
            Which limit to return where ``omega_dot``, ``q_ddot`` and ``tau_ff`` jump (the
            start and end of every swing): ``'right'`` (default, the values just after: the
            reference is right-continuous) or ``'left'`` (just before). Elsewhere both agree.

        Returns
        -------
        ReferenceArrays
            Arrays of length n, in the order of ``ts``.

        Raises
        ------
        InvalidInputError
            Non-finite times or an unknown ``side``.

        """
        if side not in ('right', 'left'):
            raise InvalidInputError(f"side must be 'right' or 'left', got {side!r}")
        tt = np.atleast_1d(np.asarray(ts, dtype=float)).reshape(-1)
        if not np.all(np.isfinite(tt)):
            raise InvalidInputError('sample times must be finite')
        n = tt.size
        if not self._swings or n == 0:
            return self._rest(tt, end=False)
        parts: list[tuple[NDArray[np.int64], ReferenceArrays]] = []
        # the swing in progress (right: started at or before t; left: strictly before t);
        # past its end, a swing holds rest at its end vertex (its plan holds phi_end)
        which = np.searchsorted(self._starts, tt + (_TIME_EPS if side == 'right' else -_TIME_EPS),
                                side=side) - 1
        before = which < 0
        if np.any(before):
            sel = np.flatnonzero(before)
            parts.append((sel, self._rest(tt[sel], end=False)))
        for k in np.unique(which[~before]):
            sel = np.flatnonzero(which == k)
            sw = self._swings[int(k)]
            T = sw.plan.duration
            # times within 1 ns of the swing end count as the end (sums of durations round)
            tl = np.clip(tt[sel] - sw.t0, 0.0, None)
            tl = np.where(np.abs(tl - T) <= _TIME_EPS, T, tl)
            rest = tl >= T if side == 'right' else tl > T
            parts.append((sel, self._swing_arrays(sw, tt[sel], np.where(rest, T + 1.0, tl))))
        return _merge(n, parts)

    def sample(self, t: float, side: str = 'right') -> ReferenceSample:
        """
        Return the reference at time ``t`` [s] (rest before 0 and after ``duration``).

        Same values as :meth:`sample_many`; inside a swing a scalar path (the controller
        calls it every tick) avoids the vectorised bookkeeping.
        """
        t = float(t)
        if side not in ('right', 'left') or not math.isfinite(t) or not self._swings:
            return self.sample_many(np.array([t]), side).at(0)
        shift = _TIME_EPS if side == 'right' else -_TIME_EPS
        k = int(np.searchsorted(self._starts, t + shift, side=side)) - 1
        if k < 0:
            return self.sample_many(np.array([t]), side).at(0)
        sw = self._swings[k]
        T = sw.plan.duration
        tl = max(t - sw.t0, 0.0)
        if abs(tl - T) <= _TIME_EPS:
            tl = T
        if (tl >= T) if side == 'right' else (tl > T):
            return self.sample_many(np.array([t]), side).at(0)
        pos, quat, omega, omega_dot, q, q_dot, q_ddot = (
            a[0] for a in _swing_state(sw, np.array([tl]), self.params.shell_radius))
        x = np.concatenate([pos, quat, omega, q, q_dot])
        H = np.empty((5, 5))
        h = np.empty(5)
        self._model.blocks_into(x, H, h)
        out = H @ np.concatenate([omega_dot, q_ddot]) + h
        return ReferenceSample(t=t, position=pos, quaternion=quat, omega=omega,
                               omega_dot=omega_dot, q=q, q_dot=q_dot, q_ddot=q_ddot,
                               tau_ff=out[3:], residual=out[:3], segment=sw.segment)

    def rest_times(self) -> FloatArray:
        """
        Return the times the reference is at rest: segment boundaries and every swing's ends.

        Every swing is rest-to-rest (pendulum hanging, shell still), so a long segment split
        into several swings (``PlanLimits.max_duration_s``) has rest points inside it: a new
        plan may start there exactly, as at a vertex [s].
        """
        return np.unique(np.concatenate([np.asarray(self.segment_boundaries, dtype=float),
                                         self.jump_times()]))

    def jump_times(self) -> FloatArray:
        """Return the times where accelerations and torques jump (swing starts and ends) [s]."""
        if not self._swings:
            return np.zeros(0)
        ends = np.array([sw.t1 for sw in self._swings])
        return np.unique(np.concatenate([self._starts, ends]))

    def sample_rate(self, rate_hz: float, split_jumps: bool = False) -> ReferenceArrays:
        """
        Return samples at ``rate_hz`` from 0 to ``duration`` (both ends included).

        Parameters
        ----------
        rate_hz : float
            Sample rate [Hz].
        split_jumps : bool
            At every swing start and end (where the accelerations and torques jump) emit two
            samples with the same time, the left limit first, then the right limit, so that
            :class:`SampledTrajectory` reproduces the jumps exactly. Default False: a uniform,
            strictly increasing grid (valid ``time_from_start`` of trajectory messages), with
            the right limit at a jump. Jump times are on the grid when
            ``ReferenceOptions.time_quantum_s`` is a multiple of ``1 / rate_hz``.

        Returns
        -------
        ReferenceArrays
            Strictly increasing times (non-decreasing with ``split_jumps``).

        """
        ts = sample_times(self.duration, rate_hz)
        jumps = self.jump_times()
        if not split_jumps or jumps.size == 0:
            return self.sample_many(ts)
        tol = 1e-9 / rate_hz
        # snap grid points onto jump times (rounding), then add the jumps not on the grid
        near = np.searchsorted(jumps, ts)
        for j in (np.maximum(near - 1, 0), np.minimum(near, len(jumps) - 1)):
            hit = np.abs(ts - jumps[j]) <= tol
            ts[hit] = jumps[j][hit]
        ts = np.unique(np.concatenate([ts, jumps]))
        is_jump = np.isin(ts, jumps)
        right = self.sample_many(ts, 'right')
        left = self.sample_many(ts[is_jump], 'left')
        order = np.concatenate([np.arange(len(ts)), np.flatnonzero(is_jump)]).astype(float)
        order[len(ts):] -= 0.5  # left limits just before their right limits
        perm = np.argsort(order, kind='stable')
        names = ('t', 'position', 'quaternion', 'omega', 'omega_dot', 'q', 'q_dot', 'q_ddot',
                 'tau_ff', 'residual', 'segment')
        return ReferenceArrays(**{name: np.concatenate([getattr(right, name),
                                                        getattr(left, name)])[perm]
                                  for name in names})


def _merge(n: int, parts: list[tuple[NDArray[np.int64], ReferenceArrays]]) -> ReferenceArrays:
    names = ('t', 'position', 'quaternion', 'omega', 'omega_dot', 'q', 'q_dot', 'q_ddot',
             'tau_ff', 'residual', 'segment')
    if len(parts) == 1 and parts[0][0].size == n and np.all(parts[0][0] == np.arange(n)):
        return parts[0][1]
    out = {}
    first = parts[0][1]
    for name in names:
        ref = getattr(first, name)
        out[name] = np.empty((n,) + ref.shape[1:], dtype=ref.dtype)
    for sel, arr in parts:
        for name in names:
            out[name][sel] = getattr(arr, name)
    return ReferenceArrays(**out)


# ----------------------------------------------------------------------------- planning
def _start_gimbal(state: SphereState) -> tuple[FloatArray, float, float]:
    """Hanging gimbal angles for the start orientation nearest the start state's q."""
    q1a, q2a = (float(v) for v in gimbal_from_direction(_hanging_direction(state.quaternion)))
    options = []
    for branch, q1b, q2b in ((1.0, q1a, q2a), (-1.0, q1a + math.pi, math.pi - q2a)):
        cand = np.array([q1b + _TWO_PI * round((state.q[0] - q1b) / _TWO_PI),
                         q2b + _TWO_PI * round((state.q[1] - q2b) / _TWO_PI)])
        options.append((float(np.linalg.norm(cand - state.q)), cand, branch,
                        float(cand[1] - q2b)))
    _, q, branch, q2_offset = min(options, key=lambda item: item[0])
    return q, branch, q2_offset


def _build_swing(t0: float, plan: RestToRestPlan, segment: int, phi0: float, xy: FloatArray,
                 quat0: FloatArray, heading: float, branch: float, q2_offset: float,
                 q1_start: float, radius: float, options: ReferenceOptions,
                 length: float) -> _Swing:
    t_vec = np.array([math.cos(heading), math.sin(heading), 0.0])
    n_vec = np.array([-t_vec[1], t_vec[0], 0.0])  # z x t
    rot_t = quats_to_matrices(quat0).T

    def make(grid_t: FloatArray, grid_q1: FloatArray) -> _Swing:
        return _Swing(t0=t0, plan=plan, segment=segment, phi0=phi0, start_xy=xy, quat0=quat0,
                      t_vec=t_vec, n_vec=n_vec, u_sh=rot_t @ t_vec, w_sh=rot_t @ _Z,
                      branch=branch, q2_offset=q2_offset, grid_t=grid_t, grid_q1=grid_q1)

    m = options.grid_points
    while True:
        gt = np.linspace(0.0, plan.duration, m)
        probe = make(gt, np.zeros(m))
        _, _, _, _, d, d1, d2 = _swing_kinematics(probe, gt, radius)
        q1_raw, _, _, _, c2 = _gimbal(branch, q2_offset, d, d1, d2)
        worst = int(np.argmin(np.abs(c2)))
        if abs(c2[worst]) < options.min_gimbal_cos:
            raise _GimbalError(
                f'segment {segment} (heading {math.degrees(heading):.1f} deg, length '
                f'{length:.3g} m) would bring the pendulum gimbal to |cos q2| = '
                f'{abs(c2[worst]):.3g} < min_gimbal_cos = {options.min_gimbal_cos:g} '
                f'(near its singularity q2 = +-90 deg) {gt[worst]:.3g} s into a swing')
        steps = np.abs(wrap_angle(np.diff(q1_raw)))
        if steps.size == 0 or float(steps.max()) < 0.5 * math.pi or m > 100000:
            break
        m = 2 * m - 1
    q1 = np.unwrap(q1_raw)
    q1 += _TWO_PI * round((q1_start - q1[0]) / _TWO_PI)
    return make(gt, q1)


def plan_polyline(start_state: SphereState, vertices: ArrayLike,
                  params: SphereParams = SphereParams(), limits: PlanLimits = PlanLimits(),
                  options: ReferenceOptions = ReferenceOptions(),
                  planner: GeometricPhasePlanner | None = None,
                  budget: WorkBudget | None = None) -> Trajectory:
    """
    Plan the 3-D reference that rolls a polyline with rest at every vertex.

    Parameters
    ----------
    start_state : SphereState
        Start of the motion: its position and orientation are used, the robot is taken at rest
        with the pendulum hanging (its velocities are ignored; ``q`` picks the gimbal branch
        and the multiples of 2 pi).
    vertices : array_like, shape (M, 2)
        Waypoints [m], visited in order after the start position; leading vertices at the
        start (closer than 1e-9 m) are skipped, so the output of
        :func:`~ros_sphere_robot.core.paths.contact_path` can be passed directly.
    params : SphereParams
        Robot model (torques and the hoop-pendulum of the planner).
    limits : PlanLimits
        Limits from which the swing durations are chosen.
    options : ReferenceOptions
        Gimbal margin, dwell at the vertices.
    planner : GeometricPhasePlanner, optional
        Reuse a planner built for ``HoopPendulum.from_sphere(params)`` (its caches; its
        ``shape`` then overrides ``options.swing_shape``).
    budget : WorkBudget, optional
        Its deadline is checked before every leg (and zigzag) planned; none by default.

    Returns
    -------
    Trajectory
        Duration 0 (rest at the start) when there is no segment.

    Raises
    ------
    PathError
        Mis-shaped or non-finite vertices.
    UnreachableError
        A segment cannot be planned under ``limits`` or passes near the gimbal singularity.
    BudgetExceededError
        The budget's deadline passed before the last leg was planned (the message says how
        many of the segments were done).

    """
    if not isinstance(start_state, SphereState):
        raise InvalidInputError(f'start_state must be a SphereState, got {type(start_state)}')
    pts = np.asarray(vertices, dtype=float)
    if pts.ndim != 2 or pts.shape[1] != 2 or not np.all(np.isfinite(pts)):
        raise PathError(f'vertices must be finite with shape (M, 2), got {pts.shape}')
    start_xy = start_state.position.copy()
    first = 0
    while first < len(pts) and np.hypot(*(pts[first] - start_xy)) <= 1e-9:
        first += 1
    poly = np.vstack([start_xy[None, :], pts[first:]])
    _, lengths = polyline_segments(poly)
    if np.any(lengths <= 1e-12):
        k = int(np.argmax(lengths <= 1e-12))
        raise PathError(f'polyline segment {k} has zero length (duplicate vertex {k + 1}); '
                        f'validate the path first')
    R = params.shell_radius
    if planner is None:
        planner = GeometricPhasePlanner(HoopPendulum.from_sphere(params),
                                        shape=options.swing_shape)
    q_start, branch, q2_offset = _start_gimbal(start_state)
    c2_start = abs(math.cos(float(q_start[1])))
    escape_options = None
    if len(poly) > 1 and c2_start < options.min_gimbal_cos:
        # At rest inside the margin (a stop, a tracking deviation left it there): a short
        # first leg in the direction that tilts the gimbal axis away from the vertical
        # fastest, checked against a floor below the start, then the path from there.
        if c2_start < _ESCAPE_FLOOR * options.min_gimbal_cos:
            raise UnreachableError(
                f'at the start orientation the hanging pendulum sits at |cos q2| = '
                f'{c2_start:.3g} < {_ESCAPE_FLOOR:g} x min_gimbal_cos = '
                f'{_ESCAPE_FLOOR * options.min_gimbal_cos:g} (the first shell gimbal axis '
                f'nearly vertical: the gimbal singularity); no reference can start there')
        escape_xy = _escape_vertex(start_state.quaternion, start_xy, poly[1], c2_start,
                                   params.shell_radius, options)
        poly = np.vstack([poly[:1], escape_xy[None, :], poly[1:]])
        escape_options = dataclasses.replace(options, min_gimbal_cos=0.5 * c2_start,
                                             auto_tack=False)
    swings: list[_Swing] = []
    boundaries = [0.0]
    verts = [poly[0]]
    quats = [start_state.quaternion.copy()]
    t = 0.0
    q1 = float(q_start[0])
    budget = budget or WorkBudget(what='polyline plan')
    for k in range(len(poly) - 1):
        try:
            budget.check()
        except BudgetExceededError as exc:
            raise BudgetExceededError(f'{exc}: {k} of {len(poly) - 1} segment(s) planned '
                                      f'({t:.6g} s of motion)') from exc
        # legs are planned from time 0 and then placed on the timeline
        leg_options = escape_options if k == 0 and escape_options is not None else options
        try:
            legs = [_plan_leg(planner, poly[k], poly[k + 1], quats[-1], q1, branch, q2_offset,
                              len(verts) - 1, params, limits, leg_options)]
        except _GimbalError as exc:
            if not leg_options.auto_tack:
                raise
            legs = _tack(planner, poly[k], poly[k + 1], quats[-1], q1, branch, q2_offset,
                         len(verts) - 1, params, limits, options, exc, budget)
        for leg in legs:
            if len(verts) > 1:
                t += options.dwell_s
                boundaries[-1] = t
            leg = _shifted(leg, t)
            swings.extend(leg.swings)
            verts.append(leg.end_xy)
            quats.append(leg.end_quat)
            q1 = leg.end_q1
            t = leg.t_end
            boundaries.append(t)
    end_q = q_start.copy()
    if swings:
        end_q = _swing_q(swings[-1], np.array([swings[-1].plan.duration + 1.0]), R)[0]
    return Trajectory(params, np.array(verts), np.array(quats), swings, np.array(boundaries),
                      q_start, end_q)


#: A start nearer the gimbal singularity than this fraction of ``min_gimbal_cos`` is refused
#: (the escape leg's pendulum rates grow as 1 / |cos q2|).
_ESCAPE_FLOOR = 0.2


def _escape_vertex(quat: FloatArray, xy: FloatArray, toward: FloatArray, c2_start: float,
                   radius: float, options: ReferenceOptions) -> FloatArray:
    """
    End of the escape leg from a rest inside the gimbal margin.

    ``|cos q2|`` is the sine of the angle between the pendulum and the first gimbal axis g
    (the shell's y axis), which at rest is near the vertical here. The leg rolls about the
    horizontal axis along g's tilt: g's component along the rolling axis stays, its vertical
    part turns into the travel direction, so g tilts further from the vertical as the shell
    rolls either way, and the pendulum, which swings in the vertical plane of travel, never
    comes nearer g than at the start. It rolls the angle that brings ``|cos q2|`` at rest to
    twice ``min_gimbal_cos``, in whichever of the two headings is nearer the next vertex.
    """
    target = min(0.9, 2.0 * options.min_gimbal_cos)
    g = quats_to_matrices(quat)[:, 1]
    cos_tilt = math.sqrt(max(1e-12, 1.0 - c2_start * c2_start))
    phi = math.acos(min(1.0, math.sqrt(1.0 - target * target) / cos_tilt))
    toward_heading = math.atan2(float(toward[1] - xy[1]), float(toward[0] - xy[0]))
    if math.hypot(float(g[0]), float(g[1])) < 1e-9:
        heading = toward_heading                  # g vertical: every heading tilts it
    else:
        heading = math.atan2(-float(g[0]), float(g[1]))   # rolling axis (-sin a, cos a) = g
        if math.cos(heading - toward_heading) < 0.0:
            heading += math.pi
    length = radius * phi
    return np.array([xy[0] + length * math.cos(heading), xy[1] + length * math.sin(heading)])


class _GimbalError(UnreachableError):
    """A leg would pass near the gimbal singularity (internal: triggers tacking)."""


@dataclass(frozen=True)
class _Leg:
    """One straight leg of the rolled polyline, planned (internal)."""

    swings: list[_Swing]
    end_xy: FloatArray
    end_quat: FloatArray
    end_q1: float
    t_end: float


def _shifted(leg: _Leg, delay: float) -> _Leg:
    """Return ``leg`` started ``delay`` seconds later."""
    return _Leg(swings=[dataclasses.replace(sw, t0=sw.t0 + delay) for sw in leg.swings],
                end_xy=leg.end_xy, end_quat=leg.end_quat, end_q1=leg.end_q1,
                t_end=leg.t_end + delay)


def _plan_leg(planner: GeometricPhasePlanner, xy0: FloatArray, xy1: FloatArray,
              quat0: FloatArray, q1: float, branch: float, q2_offset: float, segment: int,
              params: SphereParams, limits: PlanLimits, options: ReferenceOptions) -> _Leg:
    """Plan the straight leg ``xy0 -> xy1`` from rest with orientation ``quat0``, from t = 0."""
    R = params.shell_radius
    t = 0.0
    dx, dy = float(xy1[0] - xy0[0]), float(xy1[1] - xy0[1])
    L = math.hypot(dx, dy)
    a = math.atan2(dy, dx)
    plans = planner.plan_with_limits(L / R, limits, options.time_quantum_s)
    swings = []
    phi0 = 0.0
    for plan in plans:
        sw = _build_swing(t, plan, segment, phi0, np.asarray(xy0, dtype=float), quat0, a,
                          branch, q2_offset, q1, R, options, L)
        swings.append(sw)
        q1 = float(sw.grid_q1[-1])
        phi0 += plan.phi_end
        t += plan.duration
    # orientation at the end vertex, composed the way the swings compose it (so the
    # reference quaternion is continuous, with no sign flip, across the vertices)
    half = 0.5 * L / R
    qn = np.array([-math.sin(a) * math.sin(half), math.cos(a) * math.sin(half), 0.0,
                   math.cos(half)])
    quat1 = quats_multiply(qn, quat0)
    return _Leg(swings=swings, end_xy=np.asarray(xy1, dtype=float).copy(),
                end_quat=quat1 / np.linalg.norm(quat1), end_q1=q1, t_end=t)


def _tack(planner: GeometricPhasePlanner, xy0: FloatArray, xy1: FloatArray, quat0: FloatArray,
          q1: float, branch: float, q2_offset: float, segment: int, params: SphereParams,
          limits: PlanLimits, options: ReferenceOptions, cause: UnreachableError,
          budget: WorkBudget) -> list[_Leg]:
    """
    Replace a segment the gimbal cannot roll by a zigzag of legs (tacking), or raise.

    The segment is split into ``n`` legs (n = 2, 4, ... up to ``options.max_tack_legs``) that
    leave the straight line at +-alpha alternately and return to it every second vertex; the
    first pattern whose legs all pass the gimbal check is used. Each leg is planned from
    t = 0 (the caller places them and adds the dwell).
    """
    d = np.asarray(xy1, dtype=float) - np.asarray(xy0, dtype=float)
    L = float(np.hypot(*d))
    along = d / L
    side = np.array([-along[1], along[0]])
    for n in range(2, options.max_tack_legs + 1, 2):
        for alpha in options.tack_angles_deg:
            for sign in (1.0, -1.0):
                off = sign * (L / n) * math.tan(math.radians(alpha))
                pts = [np.asarray(xy0, dtype=float) + (j * L / n) * along
                       + (off if j % 2 else 0.0) * side for j in range(n + 1)]
                pts[-1] = np.asarray(xy1, dtype=float).copy()
                budget.check()
                legs: list[_Leg] = []
                quat, q1_leg = quat0, q1
                try:
                    for j in range(n):
                        leg = _plan_leg(planner, pts[j], pts[j + 1], quat, q1_leg, branch,
                                        q2_offset, segment + j, params, limits, options)
                        legs.append(leg)
                        quat, q1_leg = leg.end_quat, leg.end_q1
                except _GimbalError:
                    continue
                return legs
    raise UnreachableError(f'{cause}; no zigzag of up to {options.max_tack_legs} legs at '
                           f'{", ".join(f"{x:g}" for x in options.tack_angles_deg)} deg '
                           f'avoids it either') from cause


def plan_to_pose(start_state: SphereState, goal_xy: ArrayLike, goal_quaternion: ArrayLike,
                 params: SphereParams = SphereParams(), limits: PlanLimits = PlanLimits(),
                 pose_options: PoseGoalOptions = PoseGoalOptions(),
                 options: ReferenceOptions = ReferenceOptions(),
                 planner: GeometricPhasePlanner | None = None,
                 budget: WorkBudget | None = None) -> Trajectory:
    """
    Plan the 3-D reference to a goal position and shell orientation.

    The polyline comes from
    :func:`~ros_sphere_robot.core.orientation.pose_goal_candidates` (shortest first); a
    candidate whose reference would pass near the gimbal singularity is skipped (no zigzag:
    it would change the final orientation), and up to 4 multistart rounds with derived seeds
    are tried (deterministic).

    Parameters
    ----------
    start_state : SphereState
        Start (at rest, pendulum hanging; see :func:`plan_polyline`).
    goal_xy : array_like, shape (2,)
        Goal position [m].
    goal_quaternion : array_like, shape (4,)
        Goal shell orientation (x, y, z, w).
    params : SphereParams
        Robot model.
    limits : PlanLimits
        Swing duration limits.
    pose_options : PoseGoalOptions
        Options of the polyline solver.
    options : ReferenceOptions
        Reference options.
    planner : GeometricPhasePlanner, optional
        Planner to reuse.
    budget : WorkBudget, optional
        One budget for the whole goal: every round of the solver spends its residual
        evaluations from it, every candidate planned checks its deadline; default
        ``WorkBudget(pose_options.max_evaluations)``.

    Returns
    -------
    Trajectory
        Ends at rest at the goal position and orientation.

    Raises
    ------
    InvalidInputError
        Malformed goal.
    ConvergenceError
        The polyline solver found no solution.
    UnreachableError
        Every solution found is too long or passes near the gimbal singularity.
    BudgetExceededError
        The budget ran out before a feasible candidate was found.

    """
    if not isinstance(start_state, SphereState):
        raise InvalidInputError(f'start_state must be a SphereState, got {type(start_state)}')
    if planner is None:
        planner = GeometricPhasePlanner(HoopPendulum.from_sphere(params),
                                        shape=options.swing_shape)
    goal_q = unit_quaternion('goal_quaternion', goal_quaternion)
    d_goal = _hanging_direction(goal_q)
    c2_goal = math.hypot(float(d_goal[0]), float(d_goal[2]))
    if c2_goal < options.min_gimbal_cos:
        raise UnreachableError(
            f'pose goal: at the goal orientation the hanging pendulum would sit at |cos q2| = '
            f'{c2_goal:.3g} < min_gimbal_cos = {options.min_gimbal_cos:g} (the first shell '
            f'gimbal axis nearly vertical: the gimbal singularity); choose another orientation')
    # a zigzag would change the final orientation: candidates are taken as they are
    no_tack = dataclasses.replace(options, auto_tack=False)
    if budget is None:
        budget = WorkBudget(pose_options.max_evaluations, what='pose goal')
    reasons: list[str] = []
    n_tried = 0
    for attempt in range(_POSE_ATTEMPTS):
        opts = dataclasses.replace(pose_options, seed=(pose_options.seed + 7919 * attempt)
                                   % (2 ** 31 - 1))
        try:
            candidates = pose_goal_candidates(start_state.position, start_state.quaternion,
                                              goal_xy, goal_quaternion, params.shell_radius,
                                              opts, budget)
            for cand in candidates:
                n_tried += 1
                try:
                    return plan_polyline(start_state, cand.vertices[1:], params, limits,
                                         no_tack, planner, budget)
                except UnreachableError as exc:
                    reasons.append(str(exc))
        except BudgetExceededError as exc:
            if not reasons:
                raise
            raise BudgetExceededError(f'{exc}; the {n_tried} polyline(s) found before are '
                                      f'infeasible, first reason: {reasons[0]}') from exc
    raise UnreachableError(f'pose goal: all {n_tried} polyline(s) found are infeasible; '
                           f'first reason: {reasons[0]}')


# ----------------------------------------------------------------------------- sampled
class SampledTrajectory:
    """
    A reference rebuilt from samples at a fixed rate (what trajectory messages carry).

    Interpolation between samples ``i`` and ``i + 1`` (``h = t[i+1] - t[i]``):

    * position: quintic Hermite from position, velocity ``R (omega_y, -omega_x)`` and
      acceleration ``R (omega_dot_y, -omega_dot_x)`` (the rolling constraint);
    * ``q``: quintic Hermite from ``q``, ``q_dot``, ``q_ddot``; ``q_dot`` and ``q_ddot`` its
      derivatives;
    * ``omega``: cubic Hermite from ``omega`` and ``omega_dot``; ``omega_dot`` its derivative;
    * orientation: ``exp(r(s)) R_i`` with ``r`` the cubic Hermite in rotation-vector space from
      ``r(0) = 0``, ``r(h) = log(R_{i+1} R_i^T)`` and end rates ``omega_i``,
      ``omega_{i+1} - r(h) x omega_{i+1} / 2`` (first-order inverse left Jacobian);
    * ``tau_ff``, ``residual``: linear; ``segment``: that of sample ``i``.

    Jumps of the accelerations and torques (at every swing start and end, where the robot is
    at rest): a sample at rest is taken to carry the right limit (what
    :meth:`Trajectory.sample_many` returns); the interval that ends there uses end values
    implied by lower-order interpolants instead (see ``_end_values``). At a time given twice
    (the left then the right limit, ``Trajectory.sample_rate(rate, split_jumps=True)``) the
    interval before uses the left sample and the interval after the right one, so the jumps
    are reproduced exactly.

    Parameters
    ----------
    arrays : ReferenceArrays
        Samples with increasing times (e.g. ``Trajectory.sample_rate(200.0)``).
    radius : float
        Shell radius R [m] (rolling constraint for the position derivatives).
    segment_boundaries : array_like, optional
        As :attr:`Trajectory.segment_boundaries`; default: the first time of each segment
        index, then the last time.

    Raises
    ------
    InvalidInputError
        No sample, decreasing or non-finite times, inconsistent shapes.

    """

    def __init__(self, arrays: ReferenceArrays, radius: float,
                 segment_boundaries: ArrayLike | None = None) -> None:
        t = np.asarray(arrays.t, dtype=float)
        n = t.size
        if n < 1 or t.ndim != 1:
            raise InvalidInputError('a sampled trajectory needs at least one sample')
        shapes = {'position': 2, 'quaternion': 4, 'omega': 3, 'omega_dot': 3, 'q': 2,
                  'q_dot': 2, 'q_ddot': 2, 'tau_ff': 2, 'residual': 3}
        for name, k in shapes.items():
            arr = np.asarray(getattr(arrays, name), dtype=float)
            if arr.shape != (n, k) or not np.all(np.isfinite(arr)):
                raise InvalidInputError(f'sampled trajectory: {name} must be finite with shape '
                                        f'({n}, {k}), got {arr.shape}')
        dt = np.diff(t)
        triple = np.any((dt[1:] == 0.0) & (dt[:-1] == 0.0))
        if not np.all(np.isfinite(t)) or np.any(dt < 0.0) or triple:
            raise InvalidInputError('sampled trajectory: times must be finite and increasing '
                                    '(at most two equal: the left and right limits of a jump)')
        if not (math.isfinite(radius) and radius > 0.0):
            raise InvalidInputError(f'radius must be positive, got {radius!r}')
        self.arrays = arrays
        self.radius = float(radius)
        self._t0 = float(t[0])
        self.duration = float(t[-1])
        seg = np.asarray(arrays.segment, dtype=np.int64)
        if segment_boundaries is None:
            change = np.flatnonzero(np.diff(seg) != 0) + 1
            bounds = np.concatenate([[t[0]], t[change], [t[-1]]])
        else:
            bounds = np.asarray(segment_boundaries, dtype=float)
        self.segment_boundaries = bounds
        quat = np.asarray(arrays.quaternion, dtype=float)
        quat = quat / np.linalg.norm(quat, axis=1, keepdims=True)
        # keep consecutive quaternions in one hemisphere
        flip = np.concatenate([[1.0], np.sign(np.einsum('ij,ij->i', quat[1:], quat[:-1]))])
        flip[flip == 0.0] = 1.0
        self._quat = quat * np.cumprod(flip)[:, None]
        if n > 1:
            rel = quats_multiply(self._quat[1:], quats_conjugate(self._quat[:-1]))
            self._delta = quats_to_rotvecs(rel)
        else:
            self._delta = np.zeros((0, 3))
        self._end_values(t)

    def _end_values(self, t: FloatArray) -> None:
        """
        Accelerations and torques at the end of every interval, as seen from inside it.

        A sample at rest (zero omega and q_dot) is where a swing starts or ends; it carries the
        right limit of the jumping accelerations and torques (``Trajectory.sample_many``'s
        default), which is wrong for the interval that ends there. Unless the left limit is
        given explicitly (a duplicated time), the end values of such an interval are replaced
        by those implied by the lower-order interpolants that do not need them: the quartic
        Hermite for ``q`` (from q, q_dot at both ends and q_ddot at the start), the quadratic
        for ``omega``, and a linear extrapolation of the torque from the previous interval.
        """
        A = self.arrays
        n = t.size
        self._omega_dot_end = np.asarray(A.omega_dot[1:], dtype=float).copy()
        self._q_ddot_end = np.asarray(A.q_ddot[1:], dtype=float).copy()
        self._tau_end = np.asarray(A.tau_ff[1:], dtype=float).copy()
        self._res_end = np.asarray(A.residual[1:], dtype=float).copy()
        if n < 2:
            return
        rest = ((np.abs(A.omega).max(axis=1) <= _REST_EPS)
                & (np.abs(A.q_dot).max(axis=1) <= _REST_EPS))
        dup_next = np.zeros(n, dtype=bool)
        dup_next[:-1] = t[1:] == t[:-1]
        suspect = np.flatnonzero(rest[1:] & ~dup_next[1:] & ~rest[:-1])
        for i in suspect:
            j = i + 1
            h = float(t[j] - t[i])
            if h <= 0.0:
                continue
            # quartic Hermite of q: its second derivative at the end
            D = A.q[j] - A.q[i] - A.q_dot[i] * h - 0.5 * A.q_ddot[i] * h * h
            E = (A.q_dot[j] - A.q_dot[i]) * h - A.q_ddot[i] * h * h
            self._q_ddot_end[i] = A.q_ddot[i] + (6.0 * E - 12.0 * D) / (h * h)
            # quadratic of omega: its derivative at the end
            self._omega_dot_end[i] = 2.0 * (A.omega[j] - A.omega[i]) / h - A.omega_dot[i]
            if i >= 1 and t[i] > t[i - 1]:
                k = h / float(t[i] - t[i - 1])
                self._tau_end[i] = A.tau_ff[i] + k * (A.tau_ff[i] - A.tau_ff[i - 1])
                self._res_end[i] = A.residual[i] + k * (A.residual[i] - A.residual[i - 1])
            else:
                self._tau_end[i] = A.tau_ff[i]
                self._res_end[i] = A.residual[i]

    def _velocity(self, omega: FloatArray) -> FloatArray:
        return centre_velocities(omega, self.radius)[:, :2]

    def sample_many(self, ts: ArrayLike) -> ReferenceArrays:
        """
        Return the interpolated references at times ``ts`` (rest outside the samples).

        Parameters
        ----------
        ts : array_like, shape (n,)
            Times [s].

        Returns
        -------
        ReferenceArrays
            Interpolated values; before the first sample, its pose with zero velocities,
            accelerations and torques (rest, pendulum hanging); after the last, the last
            sample with zero velocities and accelerations.

        """
        tt = np.atleast_1d(np.asarray(ts, dtype=float)).reshape(-1)
        if not np.all(np.isfinite(tt)):
            raise InvalidInputError('sample times must be finite')
        A = self.arrays
        t = A.t
        n = t.size
        if n == 1:
            i = np.zeros(tt.size, dtype=int)
            s = np.zeros(tt.size)
            h = np.ones(tt.size)
        else:
            i = np.clip(np.searchsorted(t, tt, side='right') - 1, 0, n - 2)
            h = t[i + 1] - t[i]
            zero = h <= 0.0  # only at a duplicated last time: take the right limit
            h = np.where(zero, 1.0, h)
            s = np.where(zero, 1.0, np.clip((tt - t[i]) / h, 0.0, 1.0))
        j = np.minimum(i + 1, n - 1)
        hh = h[:, None]
        ss = s[:, None]
        if n > 1:
            wd1, qdd1 = self._omega_dot_end[i], self._q_ddot_end[i]
            tau1, res1 = self._tau_end[i], self._res_end[i]
        else:
            wd1, qdd1, tau1, res1 = A.omega_dot[j], A.q_ddot[j], A.tau_ff[j], A.residual[j]
        v0, v1 = self._velocity(A.omega[i]), self._velocity(A.omega[j])
        a0, a1 = self._velocity(A.omega_dot[i]), self._velocity(wd1)
        pos, _ = _quintic(A.position[i], v0, a0, A.position[j], v1, a1, ss, hh)
        q, q_dot, q_ddot = _quintic(A.q[i], A.q_dot[i], A.q_ddot[i], A.q[j], A.q_dot[j],
                                    qdd1, ss, hh, second=True)
        omega, omega_dot = _cubic(A.omega[i], A.omega_dot[i], A.omega[j], wd1, ss, hh)
        if n > 1:
            delta = self._delta[i]
            w1 = A.omega[j] - 0.5 * np.cross(delta, A.omega[j])
            r, _ = _cubic(np.zeros_like(delta), A.omega[i], delta, w1, ss, hh)
            quat = quats_multiply(quats_from_rotvecs(r), self._quat[i])
        else:
            quat = self._quat[i].copy()

        tau = A.tau_ff[i] + ss * (tau1 - A.tau_ff[i])
        res = A.residual[i] + ss * (res1 - A.residual[i])
        seg = np.asarray(A.segment, dtype=np.int64)[i].copy()
        # at the last time: the last sample itself (the right limit there)
        last = tt == t[-1]
        if np.any(last) and n > 1:
            for name, arr in (('position', pos), ('q', q), ('omega', omega),
                              ('omega_dot', omega_dot), ('q_dot', q_dot), ('q_ddot', q_ddot),
                              ('tau_ff', tau), ('residual', res)):
                arr[last] = getattr(A, name)[n - 1]
            quat[last] = self._quat[n - 1]
        # hold rest outside the samples
        out_lo = tt < t[0]
        out_hi = tt > t[-1]
        for mask, k in ((out_lo, 0), (out_hi, n - 1)):
            if np.any(mask):
                pos[mask] = A.position[k]
                quat[mask] = self._quat[k]
                q[mask] = A.q[k]
                omega[mask] = 0.0
                omega_dot[mask] = 0.0
                q_dot[mask] = 0.0
                q_ddot[mask] = 0.0
                # before the start: the first sample carries the right limit of the first
                # swing's torque; at rest the hanging pendulum needs none
                tau[mask] = A.tau_ff[k] if k else 0.0
                res[mask] = A.residual[k] if k else 0.0
                seg[mask] = int(A.segment[k])
        quat /= np.linalg.norm(quat, axis=1, keepdims=True)
        return ReferenceArrays(t=tt.copy(), position=pos, quaternion=quat, omega=omega,
                               omega_dot=omega_dot, q=q, q_dot=q_dot, q_ddot=q_ddot, tau_ff=tau,
                               residual=res, segment=seg)

    def sample(self, t: float) -> ReferenceSample:
        """
        Return the interpolated reference at time ``t`` [s] (as :meth:`sample_many`).

        A scalar path (the controller calls it every tick): the same interpolants evaluated
        with Python floats for the weights, about 10x cheaper than a one-element
        :meth:`sample_many`.
        """
        t = float(t)
        if not math.isfinite(t):
            raise InvalidInputError('sample time must be finite')
        A = self.arrays
        times = A.t
        n = times.size
        if n == 1 or t < times[0] or t >= times[-1]:
            return self.sample_many(np.array([t])).at(0)
        i = min(max(int(np.searchsorted(times, t, side='right')) - 1, 0), n - 2)
        j = i + 1
        h = float(times[j] - times[i])
        if h <= 0.0:
            h, s = 1.0, 1.0
        else:
            s = min(max((t - float(times[i])) / h, 0.0), 1.0)
        R = self.radius
        w0, w1 = A.omega[i], A.omega[j]
        wd0, wd1 = A.omega_dot[i], self._omega_dot_end[i]
        pos, _ = _quintic(A.position[i], R * np.array([w0[1], -w0[0]]),
                          R * np.array([wd0[1], -wd0[0]]), A.position[j],
                          R * np.array([w1[1], -w1[0]]), R * np.array([wd1[1], -wd1[0]]), s, h)
        q, q_dot, q_ddot = _quintic(A.q[i], A.q_dot[i], A.q_ddot[i], A.q[j], A.q_dot[j],
                                    self._q_ddot_end[i], s, h, second=True)
        omega, omega_dot = _cubic(w0, wd0, w1, wd1, s, h)
        delta = self._delta[i]
        d = delta
        rate1 = w1 - 0.5 * np.array([d[1] * w1[2] - d[2] * w1[1], d[2] * w1[0] - d[0] * w1[2],
                                     d[0] * w1[1] - d[1] * w1[0]])
        r, _ = _cubic(np.zeros(3), w0, delta, rate1, s, h)
        quat = quats_multiply(quats_from_rotvecs(r[None, :]), self._quat[i][None, :])[0]
        quat /= math.sqrt(float(quat @ quat))
        return ReferenceSample(
            t=t, position=pos, quaternion=quat, omega=omega, omega_dot=omega_dot, q=q,
            q_dot=q_dot, q_ddot=q_ddot,
            tau_ff=A.tau_ff[i] + s * (self._tau_end[i] - A.tau_ff[i]),
            residual=A.residual[i] + s * (self._res_end[i] - A.residual[i]),
            segment=int(A.segment[i]))

    @classmethod
    def from_trajectory(cls, trajectory: Trajectory, rate_hz: float,
                        split_jumps: bool = False) -> SampledTrajectory:
        """Sample ``trajectory`` at ``rate_hz`` and rebuild it (what a message round trip does)."""
        return cls(trajectory.sample_rate(rate_hz, split_jumps), trajectory.params.shell_radius,
                   trajectory.segment_boundaries)


def _quintic(y0: FloatArray, v0: FloatArray, a0: FloatArray, y1: FloatArray, v1: FloatArray,
             a1: FloatArray, s: FloatArray, h: FloatArray,
             second: bool = False) -> tuple[FloatArray, ...]:
    """Quintic Hermite value, first (and second) time derivative at normalised times ``s``."""
    v0h, v1h = v0 * h, v1 * h
    a0h, a1h = a0 * h * h, a1 * h * h
    s2 = s * s
    s3 = s2 * s
    s4 = s3 * s
    s5 = s4 * s
    h00 = 1 - 10 * s3 + 15 * s4 - 6 * s5
    h10 = s - 6 * s3 + 8 * s4 - 3 * s5
    h20 = 0.5 * (s2 - 3 * s3 + 3 * s4 - s5)
    h01 = 10 * s3 - 15 * s4 + 6 * s5
    h11 = -4 * s3 + 7 * s4 - 3 * s5
    h21 = 0.5 * (s3 - 2 * s4 + s5)
    d00 = -30 * s2 + 60 * s3 - 30 * s4
    d10 = 1 - 18 * s2 + 32 * s3 - 15 * s4
    d20 = 0.5 * (2 * s - 9 * s2 + 12 * s3 - 5 * s4)
    d11 = -12 * s2 + 28 * s3 - 15 * s4
    d21 = 0.5 * (3 * s2 - 8 * s3 + 5 * s4)
    val = h00 * y0 + h10 * v0h + h20 * a0h + h01 * y1 + h11 * v1h + h21 * a1h
    der = (d00 * y0 + d10 * v0h + d20 * a0h - d00 * y1 + d11 * v1h + d21 * a1h) / h
    if not second:
        return val, der
    e00 = -60 * s + 180 * s2 - 120 * s3
    e10 = -36 * s + 96 * s2 - 60 * s3
    e20 = 0.5 * (2 - 18 * s + 36 * s2 - 20 * s3)
    e11 = -24 * s + 84 * s2 - 60 * s3
    e21 = 0.5 * (6 * s - 24 * s2 + 20 * s3)
    acc = (e00 * (y0 - y1) + e10 * v0h + e20 * a0h + e11 * v1h + e21 * a1h) / (h * h)
    return val, der, acc


def _cubic(y0: FloatArray, v0: FloatArray, y1: FloatArray, v1: FloatArray, s: FloatArray,
           h: FloatArray) -> tuple[FloatArray, FloatArray]:
    """Cubic Hermite value and time derivative at normalised times ``s`` (interval h)."""
    s2 = s * s
    s3 = s2 * s
    val = ((2 * s3 - 3 * s2 + 1) * y0 + (s3 - 2 * s2 + s) * h * v0 + (-2 * s3 + 3 * s2) * y1
           + (s3 - s2) * h * v1)
    der = ((6 * s2 - 6 * s) * (y0 - y1) / h + (3 * s2 - 4 * s + 1) * v0
           + (3 * s2 - 2 * s) * v1)
    return val, der


# ----------------------------------------------------------------------------- smooth mode
@dataclass(frozen=True)
class SmoothOptions:
    """
    Options of the approximate smooth mode (:func:`plan_smooth`).

    Attributes
    ----------
    corner_fraction : float
        Each corner is replaced by a curve that starts and ends this fraction of the shorter
        adjacent segment before and after the vertex (at most 0.5) [-].
    max_corner_m : float
        Cap on that distance [m].
    sample_rate_hz : float
        Rate of the dense samples the reference is built from [Hz].

    """

    corner_fraction: float = param(0.4, unit='', low=0.01, high=0.5,
                                   description='Corner curves start and end this fraction of '
                                               'the shorter adjacent segment from the vertex.')
    max_corner_m: float = param(0.3, unit='m', low=1e-3, high=100.0,
                                description='Cap on the corner curve distance from a vertex.')
    sample_rate_hz: float = param(1000.0, unit='Hz', low=50.0, high=20000.0,
                                  description='Rate of the dense samples of a smooth reference.')

    def __post_init__(self) -> None:
        check_fields(self)


def _smooth_path(poly: FloatArray, options: SmoothOptions,
                 ds: float) -> tuple[FloatArray, FloatArray, FloatArray, FloatArray]:
    """
    Arc-length table of the polyline with G2 corners: s, position (n, 2), heading, curvature.

    Each corner P is replaced by the cubic Bezier (P - d t_in, P, P, P + d t_out): tangent to
    both lines and of zero curvature at its ends, so the curvature is continuous.
    """
    _, lengths = polyline_segments(poly)
    m = len(poly)
    d = np.zeros(m)
    for k in range(1, m - 1):
        d[k] = min(options.corner_fraction * min(lengths[k - 1], lengths[k]),
                   options.max_corner_m)
    pts, head, curv = [], [], []

    def add_line(a: FloatArray, b: FloatArray) -> None:
        L = float(np.hypot(*(b - a)))
        n = max(2, int(math.ceil(L / ds)) + 1)
        u = np.linspace(0.0, 1.0, n)
        pts.append(a + u[:, None] * (b - a))
        head.append(np.full(n, math.atan2(b[1] - a[1], b[0] - a[0])))
        curv.append(np.zeros(n))

    def add_corner(b0: FloatArray, p: FloatArray, b3: FloatArray) -> None:
        approx = float(np.hypot(*(p - b0)) + np.hypot(*(b3 - p)))
        n = max(9, int(math.ceil(approx / ds)) + 1)
        u = np.linspace(0.0, 1.0, n)[:, None]
        pos = (1 - u) ** 3 * b0 + 3 * u * (1 - u) * p + u ** 3 * b3
        d1 = -3 * (1 - u) ** 2 * b0 + 3 * (1 - 2 * u) * p + 3 * u ** 2 * b3
        d2 = 6 * (1 - u) * b0 - 6 * p + 6 * u * b3
        speed = np.hypot(d1[:, 0], d1[:, 1])
        pts.append(pos)
        head.append(np.arctan2(d1[:, 1], d1[:, 0]))
        curv.append((d1[:, 0] * d2[:, 1] - d1[:, 1] * d2[:, 0]) / speed ** 3)

    start = poly[0]
    for k in range(1, m):
        t_in = (poly[k] - poly[k - 1]) / lengths[k - 1]
        end = poly[k] - d[k] * t_in
        add_line(start, end)
        if 0 < k < m - 1 and d[k] > 0.0:
            t_out = (poly[k + 1] - poly[k]) / lengths[k]
            b3 = poly[k] + d[k] * t_out
            add_corner(end, poly[k], b3)
            start = b3
        else:
            start = end
    P = np.vstack(pts)
    psi = np.unwrap(np.concatenate(head))
    kap = np.concatenate(curv)
    keep = np.concatenate([[True], np.hypot(*np.diff(P, axis=0).T) > 1e-12])
    P, psi, kap = P[keep], psi[keep], kap[keep]
    s = np.concatenate([[0.0], np.cumsum(np.hypot(*np.diff(P, axis=0).T))])
    return s, P, psi, kap


def plan_smooth(start_state: SphereState, vertices: ArrayLike,
                params: SphereParams = SphereParams(), limits: PlanLimits = PlanLimits(),
                options: SmoothOptions = SmoothOptions(),
                planner: GeometricPhasePlanner | None = None) -> SampledTrajectory:
    """
    Plan an APPROXIMATE reference that rolls through rounded corners without stopping.

    Not exact (THESIS_NOTES Sec. 4): on a curve the shell needs a roll and a spin moment that
    a pendulum held in the plane of travel cannot supply. The corners of the polyline are
    replaced by G2 curves (:func:`_smooth_path`); the whole path is one geometric-phase move
    along its arc length (``phi_des = S / R``, swings from ``limits``); the shell rolls without
    slip or spin along it (orientation integrated at ``sample_rate_hz``); the pendulum keeps
    the planned angle ``theta`` in the plane of travel (axis ``-cos(theta) z - sin(theta) t``).
    ``q_dot``, ``q_ddot`` are central finite differences of ``q``; ``tau_ff`` comes from the
    pendulum rows of the full model, and the shell residual (the moment the pendulum cannot
    supply: comparable to the drive torque in the corners) is reported in ``residual``. The
    controller has to absorb it; say which mode a run used. (A quasi-static lateral lean
    that cancels the roll part of the residual was tried and diverges at these speeds.)

    Parameters
    ----------
    start_state : SphereState
        Start (at rest, pendulum hanging; as :func:`plan_polyline`).
    vertices : array_like, shape (M, 2)
        Waypoints after the start [m]; corners are cut, the last point is reached.
    params : SphereParams
        Robot model.
    limits : PlanLimits
        Limits of the move along the arc length.
    options : SmoothOptions
        Corner size and sample rate.
    planner : GeometricPhasePlanner, optional
        Planner to reuse.

    Returns
    -------
    SampledTrajectory
        Dense samples at ``options.sample_rate_hz``; segment k is the part of the path nearest
        polyline segment k (boundaries half way through the corners).

    Raises
    ------
    PathError
        Mis-shaped vertices, zero-length segments.
    UnreachableError
        The move cannot be planned under ``limits``, or the pendulum would pass near the
        gimbal singularity.

    """
    if not isinstance(start_state, SphereState):
        raise InvalidInputError(f'start_state must be a SphereState, got {type(start_state)}')
    pts = np.asarray(vertices, dtype=float)
    if pts.ndim != 2 or pts.shape[1] != 2 or not np.all(np.isfinite(pts)) or len(pts) == 0:
        raise PathError(f'vertices must be finite with shape (M >= 1, 2), got {pts.shape}')
    poly = np.vstack([start_state.position[None, :], pts])
    _, lengths = polyline_segments(poly)
    if np.any(lengths <= 1e-12):
        raise PathError('polyline has a zero-length segment; validate the path first')
    R = params.shell_radius
    if planner is None:
        planner = GeometricPhasePlanner(HoopPendulum.from_sphere(params))
    ds = 5e-4
    s_tab, p_tab, psi_tab, kap_tab = _smooth_path(poly, options, ds)
    S = float(s_tab[-1])
    plans = planner.plan_with_limits(S / R, limits, 1.0 / options.sample_rate_hz)
    dt = 1.0 / options.sample_rate_hz
    T = sum(pl.duration for pl in plans)
    n = int(round(T / dt)) + 1
    ts = np.arange(n) * dt
    phi = np.zeros(n)
    phi_d = np.zeros(n)
    phi_dd = np.zeros(n)
    theta = np.zeros(n)
    t0, phi0 = 0.0, 0.0
    for pl in plans:
        sel = (ts >= t0 - 1e-12) & (ts <= t0 + pl.duration + 1e-12)
        smp = pl.sample(np.clip(ts[sel] - t0, 0.0, pl.duration))
        phi[sel] = phi0 + smp.phi
        phi_d[sel] = smp.phi_dot
        phi_dd[sel] = smp.phi_ddot
        theta[sel] = smp.theta
        t0 += pl.duration
        phi0 += pl.phi_end
    phi[ts > t0 - 1e-12] = phi0
    arc = R * phi
    pos = np.column_stack([np.interp(arc, s_tab, p_tab[:, 0]), np.interp(arc, s_tab, p_tab[:, 1])])
    psi = np.interp(arc, s_tab, psi_tab)
    kap = np.interp(arc, s_tab, kap_tab)
    # the swings may roll slightly back at the start or past the end: straight extensions
    for mask, s_end, k in ((arc < 0.0, 0.0, 0), (arc > S, S, -1)):
        if np.any(mask):
            extra = arc[mask] - s_end
            pos[mask] = p_tab[k] + extra[:, None] * np.array([math.cos(psi_tab[k]),
                                                              math.sin(psi_tab[k])])
    tv = np.column_stack([np.cos(psi), np.sin(psi), np.zeros(n)])
    nv = np.column_stack([-np.sin(psi), np.cos(psi), np.zeros(n)])
    omega = phi_d[:, None] * nv
    omega_dot = phi_dd[:, None] * nv - (kap * R * phi_d ** 2)[:, None] * tv
    # orientation: exact rotation per step with the midpoint angular velocity
    quat = np.empty((n, 4))
    quat[0] = start_state.quaternion
    w_mid = 0.5 * (omega[1:] + omega[:-1]) + dt / 8.0 * (omega_dot[:-1] - omega_dot[1:])
    steps = quats_from_rotvecs(w_mid * dt)
    for k in range(n - 1):
        qk = quats_multiply(steps[k], quat[k])
        quat[k + 1] = qk / math.sqrt(float(qk @ qk))
    model = CompiledDynamics(params)
    q_start, branch, q2_offset = _start_gimbal(start_state)
    z = np.array([0.0, 0.0, 1.0])

    def gimbal() -> FloatArray:
        e_p = -np.cos(theta)[:, None] * z - np.sin(theta)[:, None] * tv
        d = np.einsum('nji,nj->ni', quats_to_matrices(quat), e_p)
        q1_raw, q2 = _gimbal_angles(branch, q2_offset, d)
        q1 = np.unwrap(q1_raw)
        q1 += _TWO_PI * round((q_start[0] - q1[0]) / _TWO_PI)
        return np.column_stack([q1, q2])

    def evaluate(q: FloatArray) -> tuple[FloatArray, FloatArray, FloatArray, FloatArray]:
        q_dot = np.gradient(q, dt, axis=0)
        q_ddot = np.gradient(q_dot, dt, axis=0)
        states = np.ascontiguousarray(np.concatenate([pos, quat, omega, q, q_dot], axis=1))
        Hs = np.empty((n, 5, 5))
        hs = np.empty((n, 5))
        for i in range(n):
            model.blocks_into(states[i], Hs[i], hs[i])
        out = np.einsum('nij,nj->ni', Hs, np.concatenate([omega_dot, q_ddot], axis=1)) + hs
        return q_dot, q_ddot, out[:, :3], out[:, 3:]

    q = gimbal()
    q_dot, q_ddot, res, tau = evaluate(q)
    c2 = np.abs(np.cos(q[:, 1]))
    if c2.min() < ReferenceOptions().min_gimbal_cos:
        raise UnreachableError(f'smooth mode: the pendulum gimbal would reach |cos q2| = '
                               f'{c2.min():.3g} (near its singularity q2 = +-90 deg)')
    # segment index: polyline segment k until half way through corner k + 1
    cuts = np.concatenate([[0.0], np.cumsum(lengths)])[1:-1]
    corner_arc = np.array([np.argmin(np.hypot(*(p_tab - poly[k + 1]).T)) for k in
                           range(len(cuts))], dtype=int)
    seg = np.searchsorted(s_tab[corner_arc], arc, side='right').astype(np.int64)
    bounds = np.concatenate([[0.0], [ts[int(np.argmax(arc >= c))] for c in s_tab[corner_arc]],
                             [T]])
    arrays = ReferenceArrays(t=ts, position=pos, quaternion=quat, omega=omega,
                             omega_dot=omega_dot, q=q, q_dot=q_dot, q_ddot=q_ddot, tau_ff=tau,
                             residual=res, segment=seg)
    return SampledTrajectory(arrays, R, bounds)


def warm_up(params: SphereParams = SphereParams(), limits: PlanLimits = PlanLimits(),
            options: ReferenceOptions = ReferenceOptions()) -> None:
    """
    Plan a 1 cm move once, so that the first real plan does not pay for compilation.

    The numba kernels of the planner and the dynamics compile (or load from their cache) on
    first use; a node calls this at start. Errors are ignored: a real goal reports whatever is
    wrong with these parameters.
    """
    try:
        plan_polyline(SphereState(), np.array([[0.01, 0.0]]), params, limits, options)
    except SphereRobotError:
        pass
