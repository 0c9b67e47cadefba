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
The continuous mode: roll a smooth path without stopping, consistent with the full 3-D model.

Method (``docs/paths.md``, "Continuous mode"; THESIS_NOTES Sec. 4)
--------------------------------------------------------------------
The shell's centre follows a smooth curve (:func:`~ros_sphere_robot.core.reference.curve.
fit_curve`) with a smooth time law (:func:`~ros_sphere_robot.core.reference.curve.time_law`):
centre velocity ``v`` and acceleration ``a`` are given. Everything else follows from the
balance of angular momentum about the contact point (floor axes, a level floor, the
pendulum's axial inertia ``J_a`` = 0; ``d`` the pendulum's unit body axis, ``lam`` its
horizontal part, ``P(u) = (u_y, -u_x)``)::

    J_o omega_dot + (m + m_p) R e_z x a + J_p d x d_ddot + m_p l d x a + m_p R l e_z x d_ddot
        = -m_p g l d x e_z

* its horizontal rows, with the rolling constraint ``omega_h = e_z x v / R``, are two
  equations for the lean alone::

      (J_c / R + m_p l d_z) a + J_p P(d x d_ddot) + m_p R l lam_ddot = m_p g l lam

  linearised ``(m_p R l - J_p) lam_ddot - m_p g l lam = -(J_c / R - m_p l) a``: a saddle
  (``lam ~ exp(+-w0 t)``, w0 = 14.5 rad/s for the example robot), so the bounded lean is
  two-sided: it starts before the motion (pre-actuation) and settles after it (stable
  inversion, Devasia, Chen & Paden 1996). It is solved as a boundary-value problem on the
  time grid, lean zero at both ends, by fixed-point iteration on the nonlinear terms with
  one tridiagonal solve per iteration. In a curve the lean has a part toward the centre of
  the turn: the lean-to-turn of a rolling disc comes out of the same equation;
* its vertical row gives the spin: ``J_o omega_z_dot = -m_p l [d x a]_z - J_p [d x
  d_ddot]_z``. Gravity has no vertical moment, and the lean is nearly parallel to the
  acceleration, so the spin stays tiny (it is integrated, not neglected);
* the shell's orientation is integrated from ``omega`` (fourth-order Magnus steps); the
  gimbal angles are the pendulum axis in shell axes, their rates and accelerations follow
  analytically (:func:`~ros_sphere_robot.core.reference.gimbal.gimbal_motion`);
* the motor torques come from the full model's gimbal rows, and its shell rows give the
  residual (the moment the reference asks of nothing): zero up to the time discretisation.

Why the gimbal stays clear of its singularity in a turn, without spin: rolling without spin
along a circle of radius r, a body axis tilted by ``atan(R / r)`` out of the floor, toward
the centre, turns with the heading (``e1_dot = omega x e1`` is the heading's rotation when
``tan(beta) = R kappa``). The gimbal's first axis, aligned with the rolling axis at the start,
circles that tilted axis: ``|q2|`` stays within about ``2 atan(R |kappa|)`` plus the lean
(23 deg at r = 0.5 m). A path that starts along the gimbal's first axis (the shell rolling
about an axis near that of the pendulum's swing) reaches the singularity in a quarter turn
and is refused; the polyline mode tacks there.

Limits: the curvature is refused above ``1 / min_turn_radius_m``; the speed is slowed for the
lateral and tangential accelerations; a reference whose lean (``PlanLimits.max_swing_rad``),
torque (``max_torque_nm``), speed or gimbal rate exceeds its limit is planned again slower
(up to ``slowdown_tries`` times), then refused. Approximations: the floor is taken level and
``J_a`` zero (their terms appear in the reported residual); the path is smoothed within
``tolerance_m``.

Conventions
-----------
As ``core/reference/samples.py``; time 0 is the start of the pre-actuation, the centre starts
moving ``preactuation_s`` later.
"""

from __future__ import annotations

from dataclasses import dataclass
import math

import numpy as np
from numpy.typing import ArrayLike, NDArray
from ros_sphere_robot.core.dynamics import CompiledDynamics
from ros_sphere_robot.core.errors import UnreachableError
from ros_sphere_robot.core.kinematics import quats_from_rotvecs, quats_to_matrices
from ros_sphere_robot.core.model import SphereParams, SphereState
from ros_sphere_robot.core.parameters import check_fields, param
from ros_sphere_robot.core.planner import PlanLimits
from ros_sphere_robot.core.reference.curve import (check_turn_radius, ContactCurve, fit_curve,
                                                   start_polyline, time_law, TimeLaw)
from ros_sphere_robot.core.reference.gimbal import gimbal_motion, start_gimbal
from ros_sphere_robot.core.reference.options import ReferenceOptions
from ros_sphere_robot.core.reference.sampled import SampledTrajectory
from ros_sphere_robot.core.reference.samples import ReferenceArrays
from scipy.linalg import solve_banded
from scipy.spatial import cKDTree

__all__ = ['ContinuousOptions', 'ContinuousInfo', 'ContinuousTrajectory', 'plan_continuous',
           'lean_inversion']

FloatArray = NDArray[np.float64]
_TWO_PI = 2.0 * math.pi
_MAX_ITER = 20
_SLOWDOWN = 0.75   # factor on speed and accelerations per retry


@dataclass(frozen=True)
class ContinuousOptions:
    """
    Options of the continuous mode (:func:`plan_continuous`; the generator's ``continuous.*``).

    Attributes
    ----------
    max_speed_mps : float
        Top speed of the shell centre [m/s].
    max_accel_mps2 : float
        Largest tangential acceleration [m/s^2].
    max_lateral_accel_mps2 : float
        Largest lateral (centripetal) acceleration: slows the curves [m/s^2].
    min_turn_radius_m : float
        Tighter curves of the smoothed path are refused [m].
    tolerance_m : float
        Smoothing tolerance of the path (RMS distance) [m].
    corner_fraction, max_corner_m : float
        Corners of a sparse path are rounded first, as the smooth mode does [-, m].
    smoothing_window_s : float
        Width of the time law's smoothing window [s].
    preactuation_s, settle_s : float
        Time before the motion (the lean starts first) and after it (the lean settles) [s].
    sample_rate_hz : float
        Rate of the reference's samples [Hz].
    slowdown_tries : int
        Slower plans tried when a limit is exceeded [-].

    """

    max_speed_mps: float = param(0.5, unit='m/s', low=0.01, high=5.0,
                                 description='Top speed of the continuous mode.')
    max_accel_mps2: float = param(0.25, unit='m/s^2', low=0.01, high=10.0,
                                  description='Largest tangential acceleration of the '
                                              'continuous mode.')
    max_lateral_accel_mps2: float = param(0.25, unit='m/s^2', low=0.01, high=10.0,
                                          description='Largest lateral acceleration in '
                                                      'curves (slows them).')
    min_turn_radius_m: float = param(0.2, unit='m', low=0.01, high=100.0,
                                     description='Paths curving tighter are refused.')
    tolerance_m: float = param(0.01, unit='m', low=1e-4, high=1.0,
                               description='Smoothing tolerance of the path (RMS).')
    corner_fraction: float = param(0.4, unit='', low=0.01, high=0.5,
                                   description='Corners of a sparse path are rounded from '
                                               'this fraction of the shorter adjacent '
                                               'segment.')
    max_corner_m: float = param(0.3, unit='m', low=1e-3, high=100.0,
                                description='Cap on the corner rounding distance.')
    smoothing_window_s: float = param(0.4, unit='s', low=0.01, high=10.0,
                                      description='Width of the time law smoothing window.')
    preactuation_s: float = param(0.5, unit='s', low=0.1, high=5.0,
                                  description='Lean before the centre moves (stable '
                                              'inversion).')
    settle_s: float = param(0.5, unit='s', low=0.1, high=5.0,
                            description='Lean settling after the centre stops.')
    sample_rate_hz: float = param(200.0, unit='Hz', low=50.0, high=5000.0,
                                  description='Rate of the continuous reference samples.')
    slowdown_tries: int = param(6, unit='-', low=0, high=50,
                                description='Slower plans tried when a limit is exceeded.')

    def __post_init__(self) -> None:
        check_fields(self)


@dataclass(frozen=True)
class ContinuousInfo:
    """
    Figures of a continuous plan (reported by the generator and the benchmark).

    Attributes
    ----------
    duration_s : float
        Whole reference, pre-actuation and settling included [s].
    motion_s : float
        Time the centre moves [s].
    length_m : float
        Arc length of the smoothed path [m].
    deviation_m : float
        Largest distance of the input points from the smoothed path [m].
    max_lean_rad, max_torque_nm, max_gimbal_rate_rad_s, min_gimbal_cos, max_residual_nm : float
        Extremes along the reference [rad, N m, rad/s, -, N m].
    min_speed_mps : float
        Slowest speed between the first and last 5 % of the path [m/s].
    slowdowns : int
        Times the plan was slowed down to meet a limit [-].

    """

    duration_s: float
    motion_s: float
    length_m: float
    deviation_m: float
    max_lean_rad: float
    max_torque_nm: float
    max_gimbal_rate_rad_s: float
    min_gimbal_cos: float
    max_residual_nm: float
    min_speed_mps: float
    slowdowns: int


class ContinuousTrajectory(SampledTrajectory):
    """
    A continuous-mode reference: samples, plus what a schedule and a splice need.

    At rest only at its start and end (:meth:`rest_times`). ``vertices`` are the input path
    with the start first (segment k runs from vertex k to vertex k + 1, as
    :class:`~ros_sphere_robot.core.reference.Trajectory`'s), ``curve`` and ``law`` the
    smoothed path and its time law (the law's sample k is at ``t = motion_start_s + k dt``:
    the centre moves from ``motion_start_s``), ``info`` the plan's figures.
    ``starts_at_rest`` is False for a plan spliced onto a moving one
    (:func:`~ros_sphere_robot.core.reference.splice.splice_continuous`): its curve and law
    then begin a little before its time 0 (``motion_start_s`` <= 0), where the plan it
    continues still held.
    """

    def __init__(self, arrays: ReferenceArrays, radius: float, segment_boundaries: FloatArray,
                 vertices: FloatArray, curve: ContactCurve, law: TimeLaw, motion_start_s: float,
                 info: ContinuousInfo, starts_at_rest: bool = True) -> None:
        super().__init__(arrays, radius, segment_boundaries)
        self.vertices = vertices
        self.curve = curve
        self.law = law
        self.motion_start_s = motion_start_s
        self.info = info
        self.starts_at_rest = starts_at_rest

    @property
    def n_segments(self) -> int:
        """Return the number of input segments."""
        return len(self.vertices) - 1

    def rest_times(self) -> FloatArray:
        """Return the times the robot is at rest: the start (unless spliced on) and the end [s]."""
        if not self.starts_at_rest:
            return np.array([self.duration])
        return np.array([0.0, self.duration])


def _perp_inv(u: FloatArray) -> FloatArray:
    """``P(u) = (u_y, -u_x)``: the horizontal part of ``u`` turned by -90 deg."""
    return np.column_stack([u[:, 1], -u[:, 0]])


def _second_difference(x: FloatArray, h: float, edge: FloatArray,
                       first: FloatArray | None = None) -> FloatArray:
    """Return central second differences of rows of ``x`` (``first`` or ``edge`` before)."""
    padded = np.vstack([(edge if first is None else first)[None, :], x, edge[None, :]])
    return (padded[2:] - 2.0 * padded[1:-1] + padded[:-2]) / (h * h)


def _first_difference(x: FloatArray, h: float, edge: FloatArray,
                      first: FloatArray | None = None) -> FloatArray:
    """Return central first differences of rows of ``x`` (edges as the second ones)."""
    padded = np.vstack([(edge if first is None else first)[None, :], x, edge[None, :]])
    return (padded[2:] - padded[:-2]) / (2.0 * h)


def _axis(lam: FloatArray) -> FloatArray:
    """Return the unit pendulum axis (n, 3) from its horizontal part, below the centre."""
    r2 = np.einsum('ij,ij->i', lam, lam)
    if np.any(r2 >= 1.0):
        raise UnreachableError('continuous mode: the lean would pass the horizontal')
    return np.column_stack([lam, -np.sqrt(1.0 - r2)])


def lean_inversion(accel: FloatArray, h: float, params: SphereParams,
                   left: FloatArray | None = None) -> FloatArray:
    """
    Bounded lean for a given centre acceleration: the stable inversion of the horizontal rows.

    Solves ``(J_c / R + m_p l d_z) a + J_p P(d x d_ddot) + m_p R l lam_ddot = m_p g l lam`` on
    the uniform grid (second differences, lean zero just outside both ends, or ``left`` just
    before the first sample) by iterating ``L lam = -G(lam)`` with
    ``L lam = (m_p R l - J_p) lam_ddot - m_p g l lam`` (tridiagonal) and ``G`` the rest.

    Parameters
    ----------
    accel : ndarray, shape (n, 2)
        Centre acceleration on the grid (zero near the end) [m/s^2].
    h : float
        Grid step [s].
    params : SphereParams
        Robot (J_a is not used).
    left : ndarray, shape (2,), optional
        Lean one step before the first sample (a plan that continues another one: its lean
        there); default zero, the pendulum hanging [-].

    Returns
    -------
    ndarray, shape (n, 2)
        Horizontal part of the pendulum's unit axis [-].

    Raises
    ------
    UnreachableError
        A robot whose lean is not a saddle (J_p >= m_p R l), or no convergence.

    """
    hoop = params.hoop()
    m_p, l, R, g = hoop.m_p, hoop.l, hoop.R, hoop.g
    c2 = m_p * R * l - hoop.J_p
    if c2 <= 0.0:
        raise UnreachableError('continuous mode: needs J_p < m_p R l (pendulum inertia '
                               f'{hoop.J_p:.4g} >= {m_p * R * l:.4g} kg m^2)')
    n = len(accel)
    ab = np.empty((3, n))
    ab[0] = ab[2] = c2 / (h * h)
    ab[1] = -2.0 * c2 / (h * h) - m_p * g * l
    lam = np.zeros((n, 2))
    down = np.array([0.0, 0.0, -1.0])
    first = None if left is None else _axis(np.asarray(left, dtype=float).reshape(1, 2))[0]
    for _ in range(_MAX_ITER):
        d = _axis(lam)
        d_dd = _second_difference(d, h, down, first)
        lam_dd = d_dd[:, :2]
        G = ((hoop.J_c / R + m_p * l * d[:, 2])[:, None] * accel
             + hoop.J_p * (_perp_inv(np.cross(d, d_dd)) + lam_dd))
        rhs = -G
        if first is not None:
            # the known lean before the first sample moves to the right-hand side of L
            rhs[0] -= (c2 / (h * h)) * first[:2]
        new = solve_banded((1, 1), ab, rhs)
        change = float(np.max(np.abs(new - lam)))
        lam = new
        if change < 1e-13:
            return lam
    if change < 1e-9:
        return lam
    raise UnreachableError(f'continuous mode: the lean did not converge (change {change:.2g})')


def _integrate_orientation(quat0: FloatArray, omega: FloatArray, omega_dot: FloatArray,
                           h: float) -> FloatArray:
    """Orientations (n, 4) from floor-frame ``omega`` by fourth-order Magnus steps."""
    w0, w1 = omega[:-1], omega[1:]
    rotvec = (0.5 * h * (w0 + w1) + (h * h / 12.0) * (omega_dot[:-1] - omega_dot[1:])
              + (h * h / 12.0) * np.cross(w1, w0))
    steps = quats_from_rotvecs(rotvec)
    quat = np.empty((len(omega), 4))
    x, y, z, w = (float(v) for v in quat0)
    quat[0] = quat0
    for k, (bx, by, bz, bw) in enumerate(steps.tolist()):
        # Hamilton product step * q (rotation in floor axes)
        x, y, z, w = (bw * x + bx * w + by * z - bz * y, bw * y - bx * z + by * w + bz * x,
                      bw * z + bx * y - by * x + bz * w, bw * w - bx * x - by * y - bz * z)
        norm = math.sqrt(x * x + y * y + z * z + w * w)
        x, y, z, w = x / norm, y / norm, z / norm, w / norm
        quat[k + 1] = (x, y, z, w)
    return quat


def _segments(poly: FloatArray, curve: ContactCurve, arc: FloatArray,
              t: FloatArray) -> tuple[NDArray[np.int64], FloatArray]:
    """Segment index per sample (the input segment nearest) and the segment boundaries."""
    m = len(poly)
    if m <= 2:
        return np.zeros(len(arc), dtype=np.int64), np.array([t[0], t[-1]])
    inner = poly[1:-1]
    # the curve point nearest each vertex, of those near it the one whose arc length is
    # nearest the vertex's share of the path (a path that crosses itself has two)
    steps = np.hypot(*np.diff(poly, axis=0).T)
    estimate = np.cumsum(steps)[:-1] * (curve.length / float(steps.sum()))
    dist, idx = cKDTree(curve.position).query(inner, k=min(16, len(curve.s)))
    dist, idx = np.atleast_2d(dist), np.atleast_2d(idx)
    close = dist <= dist[:, :1] + 0.02
    gap = np.where(close, np.abs(curve.s[idx] - estimate[:, None]), np.inf)
    near = np.maximum.accumulate(curve.s[idx[np.arange(len(inner)), np.argmin(gap, axis=1)]])
    seg = np.searchsorted(near, arc, side='right').astype(np.int64)
    crossing = [t[min(int(np.searchsorted(arc, c, side='left')), len(t) - 1)] for c in near]
    return seg, np.concatenate([[t[0]], crossing, [t[-1]]])


@dataclass(frozen=True)
class _Start:
    """
    What a reference continues from (plan_continuous: rest; a splice: a moving reference).

    ``quaternion`` is the orientation at the first sample, ``q`` the gimbal angles the first
    sample's q1 is unwrapped next to, ``branch`` and ``q2_offset`` as
    :func:`~ros_sphere_robot.core.reference.gimbal.gimbal_angles`; ``spin`` the spin omega_z at
    the first sample (None: from rest, zero impulse at the first sample) [rad/s], ``lean`` the
    lean one step before the first sample (None: hanging) [-].
    """

    quaternion: FloatArray
    q: FloatArray
    branch: float
    q2_offset: float
    spin: float | None = None
    lean: FloatArray | None = None

    @classmethod
    def at_rest(cls, state: SphereState) -> _Start:
        """Start from rest at ``state`` with the pendulum hanging (its q picks the branch)."""
        q_start, branch, q2_offset = start_gimbal(state)
        return cls(quaternion=state.quaternion, q=q_start, branch=branch, q2_offset=q2_offset)


def _build(start: _Start, poly: FloatArray, curve: ContactCurve, law: TimeLaw, first: int,
           params: SphereParams, options: ContinuousOptions, model: CompiledDynamics,
           t0: float = 0.0) -> tuple[ReferenceArrays, FloatArray, FloatArray, FloatArray]:
    """
    Build the reference along one time law: arrays, lean, signed cos q2, segment boundaries.

    The first sample is the law's sample ``first`` (negative: ``-first`` samples of rest
    before the law starts), at time ``t0``; ``options.settle_s`` of rest follow the law.
    """
    h = law.dt
    pre = max(0, -first)
    k0 = max(0, first)
    post = int(round(options.settle_s / h))
    S = curve.length
    arc = np.concatenate([np.full(pre, law.s[0]), law.s[k0:], np.full(post, S)])
    sd = np.concatenate([np.zeros(pre), law.s_dot[k0:], np.zeros(post)])
    sdd = np.concatenate([np.zeros(pre), law.s_ddot[k0:], np.zeros(post)])
    n = len(arc)
    t = np.arange(n) * h + t0
    pos, tan, kap = curve.at(arc)
    nrm = np.column_stack([-tan[:, 1], tan[:, 0]])
    vel = sd[:, None] * tan
    acc = sdd[:, None] * tan + (sd * sd * kap)[:, None] * nrm
    lam = lean_inversion(acc, h, params, start.lean)
    hoop = params.hoop()
    R, J_o = hoop.R, hoop.J_o
    down = np.array([0.0, 0.0, -1.0])
    before = None if start.lean is None else _axis(start.lean.reshape(1, 2))[0]
    d = _axis(lam)
    d_dot = _first_difference(d, h, down, before)
    d_dd = _second_difference(d, h, down, before)
    lam_x_a = lam[:, 0] * acc[:, 1] - lam[:, 1] * acc[:, 0]
    spin_dot = -(hoop.m_p * hoop.l * lam_x_a
                 + hoop.J_p * (d[:, 0] * d_dd[:, 1] - d[:, 1] * d_dd[:, 0])) / J_o
    impulse = np.concatenate([[0.0], np.cumsum(0.5 * (lam_x_a[1:] + lam_x_a[:-1]) * h)])
    d_x_d_dot = d[:, 0] * d_dot[:, 1] - d[:, 1] * d_dot[:, 0]
    if start.spin is not None:
        # the impulse already taken, so that the spin goes on from the given one
        impulse += -(J_o * start.spin + hoop.J_p * d_x_d_dot[0]) / (hoop.m_p * hoop.l)
    spin = -(hoop.m_p * hoop.l * impulse + hoop.J_p * d_x_d_dot) / J_o
    omega = np.column_stack([-vel[:, 1] / R, vel[:, 0] / R, spin])
    omega_dot = np.column_stack([-acc[:, 1] / R, acc[:, 0] / R, spin_dot])
    quat = _integrate_orientation(start.quaternion, omega, omega_dot, h)
    rot = quats_to_matrices(quat)
    u1 = d_dot - np.cross(omega, d)
    u2 = (d_dd - np.cross(omega_dot, d) - 2.0 * np.cross(omega, d_dot)
          + np.cross(omega, np.cross(omega, d)))
    to_shell = (lambda v: np.einsum('nji,nj->ni', rot, v))
    q1_raw, q2, q_dot, q_ddot, c2 = gimbal_motion(start.branch, start.q2_offset, to_shell(d),
                                                  to_shell(u1), to_shell(u2))
    q1 = np.unwrap(q1_raw)
    q1 += _TWO_PI * round((start.q[0] - q1[0]) / _TWO_PI)
    q = np.column_stack([q1, q2])
    states = np.ascontiguousarray(np.concatenate([pos, quat, omega, q, q_dot], axis=1))
    accels = np.concatenate([omega_dot, q_ddot], axis=1)
    out = np.empty((n, 5))
    H = np.empty((5, 5))
    hv = np.empty(5)
    for i in range(n):
        model.blocks_into(states[i], H, hv)
        out[i] = H @ accels[i] + hv
    seg, bounds = _segments(poly, curve, arc, t)
    arrays = ReferenceArrays(t=t, position=pos, quaternion=quat, omega=omega,
                             omega_dot=omega_dot, q=q, q_dot=q_dot, q_ddot=q_ddot,
                             tau_ff=out[:, 3:], residual=out[:, :3], segment=seg)
    return arrays, lam, c2, bounds


def plan_continuous(start_state: SphereState, vertices: ArrayLike,
                    params: SphereParams = SphereParams(), limits: PlanLimits = PlanLimits(),
                    options: ContinuousOptions = ContinuousOptions(),
                    reference: ReferenceOptions = ReferenceOptions()
                    ) -> ContinuousTrajectory:
    """
    Plan a reference that rolls a smooth path without stopping (the continuous mode).

    The method is in the module docstring. Limits: ``limits.max_swing_rad`` bounds the lean
    (the pendulum's angle from the vertical), ``limits.max_torque_nm`` the torques and
    ``limits.max_speed_mps`` (when set) the speed on top of ``options.max_speed_mps``;
    ``reference.min_gimbal_cos`` is the gimbal margin, ``reference.max_gimbal_rate_rad_s``
    (when set) the gimbal rates. A plan over a limit is planned again with speed and
    accelerations times 0.75 (``options.slowdown_tries`` times) before it is refused.

    Parameters
    ----------
    start_state : SphereState
        Start, at rest with the pendulum hanging (as :func:`plan_polyline`).
    vertices : array_like, shape (M, 2)
        Path points after the start, dense or sparse [m]; the last is reached exactly.
    params : SphereParams
        Robot model.
    limits : PlanLimits
        Lean, torque and speed limits.
    options : ContinuousOptions
        The mode's own limits and resolution.
    reference : ReferenceOptions
        Gimbal margin and rate limit.

    Returns
    -------
    ContinuousTrajectory
        Samples at ``options.sample_rate_hz``; segment k is the part of the path nearest
        input segment k; ``info`` has the plan's figures.

    Raises
    ------
    PathError
        Mis-shaped or non-finite vertices, a zero-length segment, a curve tighter than
        ``options.min_turn_radius_m``.
    UnreachableError
        The gimbal would come near its singularity, or a limit is still exceeded after the
        slow-downs.

    """
    poly = start_polyline(start_state, vertices)
    curve = fit_curve(poly, options.tolerance_m, options.corner_fraction, options.max_corner_m)
    check_turn_radius(curve, options.min_turn_radius_m, 'continuous mode: the smoothed path',
                      'smooth the path or use the polyline mode')
    model = CompiledDynamics(params)
    h = 1.0 / options.sample_rate_hz
    v_max = options.max_speed_mps
    if limits.max_speed_mps > 0.0:
        v_max = min(v_max, limits.max_speed_mps)
    a_t, a_n = options.max_accel_mps2, options.max_lateral_accel_mps2
    start = _Start.at_rest(start_state)
    first = -int(round(options.preactuation_s / h))
    for tries in range(options.slowdown_tries + 1):
        law = time_law(curve, v_max, a_t, a_n, options.smoothing_window_s, h)
        arrays, lam, c2, bounds = _build(start, poly, curve, law, first, params, options, model)
        figures, over = _check_limits(arrays, lam, c2, h, limits, reference)
        if not over:
            break
        if tries == options.slowdown_tries:
            raise UnreachableError(f'continuous mode: {", ".join(over)} after {tries} '
                                   f'slow-downs; lower the speed and acceleration limits')
        v_max *= _SLOWDOWN
        a_t *= _SLOWDOWN
        a_n *= _SLOWDOWN
    lean, torque, rate, c_min = figures
    inner = (law.s > 0.05 * curve.length) & (law.s < 0.95 * curve.length)
    info = ContinuousInfo(
        duration_s=float(arrays.t[-1]), motion_s=law.duration, length_m=curve.length,
        deviation_m=curve.deviation_m, max_lean_rad=lean, max_torque_nm=torque,
        max_gimbal_rate_rad_s=rate, min_gimbal_cos=c_min,
        max_residual_nm=float(np.max(np.abs(arrays.residual))),
        min_speed_mps=float(np.min(law.s_dot[inner])) if np.any(inner) else 0.0,
        slowdowns=tries)
    return ContinuousTrajectory(arrays, params.shell_radius, bounds, poly, curve, law,
                                options.preactuation_s, info)


def _check_limits(arrays: ReferenceArrays, lam: FloatArray, c2: FloatArray, h: float,
                  limits: PlanLimits, reference: ReferenceOptions
                  ) -> tuple[tuple[float, float, float, float], list[str]]:
    """
    Check a reference against the limits: its figures and the limits it exceeds.

    Returns ``(max lean [rad], max torque [N m], max gimbal rate [rad/s], min |cos q2|)`` and
    the exceeded limits (a slower plan may meet them); raises :class:`UnreachableError` when
    the gimbal comes within ``reference.min_gimbal_cos`` of its singularity (no slower plan
    helps).
    """
    c_min = float(np.min(np.abs(c2)))
    if c_min < reference.min_gimbal_cos:
        i = int(np.argmin(np.abs(c2)))
        raise UnreachableError(
            f'continuous mode: the pendulum gimbal would reach |cos q2| = {c_min:.3g} '
            f'(margin {reference.min_gimbal_cos}) at {arrays.t[i]:.2f} s, '
            f'{float(np.interp(arrays.t[i], arrays.t, _arc(arrays))):.3g} m along the '
            f'path: the shell rolls too far about the gimbal axis (the path runs along '
            f"the shell's axle); use the polyline mode, which tacks")
    lean = float(np.max(np.arcsin(np.minimum(1.0, np.hypot(lam[:, 0], lam[:, 1])))))
    torque = float(np.max(np.abs(arrays.tau_ff)))
    rate = float(np.max(np.abs(arrays.q_dot)))
    lean_rate = float(np.max(np.hypot(*np.gradient(lam, h, axis=0).T)))
    over = [f'lean {lean:.3g} rad > {limits.max_swing_rad}'] if lean > limits.max_swing_rad \
        else []
    if 0.0 < limits.max_swing_rate_rad_s < lean_rate:
        over.append(f'lean rate {lean_rate:.3g} rad/s > {limits.max_swing_rate_rad_s}')
    if 0.0 < limits.max_torque_nm < torque:
        over.append(f'torque {torque:.3g} N m > {limits.max_torque_nm}')
    if 0.0 < reference.max_gimbal_rate_rad_s < rate:
        over.append(f'gimbal rate {rate:.3g} rad/s > {reference.max_gimbal_rate_rad_s}')
    return (lean, torque, rate, c_min), over


def _arc(arrays: ReferenceArrays) -> FloatArray:
    """Distance travelled along the samples [m] (for messages)."""
    steps = np.hypot(*np.diff(arrays.position, axis=0).T)
    return np.concatenate([[0.0], np.cumsum(steps)])
