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
The APPROXIMATE smooth mode: roll through rounded corners without stopping (not exact).

:func:`plan_smooth` replaces the corners of a polyline by G2 curves and rolls the whole path
as one geometric-phase move; the pendulum cannot supply the roll and spin moments a curve
needs (THESIS_NOTES Sec. 4), so the shell residual of the result is reported, not zero. The
result is dense samples (a
:class:`~ros_sphere_robot.core.reference.sampled.SampledTrajectory`).

Conventions
-----------
As ``core/reference/samples.py``. Arc length ``s`` [m] along the rounded path, heading ``psi``
[rad] and curvature ``kappa`` [1/m] from its tables; the samples are at
``SmoothOptions.sample_rate_hz``; the gimbal margin is the default
``ReferenceOptions().min_gimbal_cos``.
"""

from __future__ import annotations

from dataclasses import dataclass
import math

import numpy as np
from numpy.typing import ArrayLike, NDArray

from ros_sphere_robot.core.dynamics import CompiledDynamics
from ros_sphere_robot.core.errors import PathError, UnreachableError
from ros_sphere_robot.core.kinematics import (quats_from_rotvecs, quats_multiply,
                                              quats_to_matrices)
from ros_sphere_robot.core.model import SphereParams, SphereState
from ros_sphere_robot.core.parameters import check_fields, param
from ros_sphere_robot.core.paths import polyline_segments
from ros_sphere_robot.core.planner import GeometricPhasePlanner, PlanLimits
from ros_sphere_robot.core.reduced import HoopPendulum
from ros_sphere_robot.core.reference.curve import round_corners, start_polyline
from ros_sphere_robot.core.reference.gimbal import gimbal_angles, start_gimbal
from ros_sphere_robot.core.reference.options import ReferenceOptions
from ros_sphere_robot.core.reference.sampled import SampledTrajectory
from ros_sphere_robot.core.reference.samples import ReferenceArrays

__all__ = ['SmoothOptions', 'plan_smooth']

FloatArray = NDArray[np.float64]
_TWO_PI = 2.0 * math.pi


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


def plan_smooth(start_state: SphereState, vertices: ArrayLike,
                params: SphereParams = SphereParams(), limits: PlanLimits = PlanLimits(),
                options: SmoothOptions = SmoothOptions(),
                planner: GeometricPhasePlanner | None = None) -> SampledTrajectory:
    """
    Plan an APPROXIMATE reference that rolls through rounded corners without stopping.

    Not exact (THESIS_NOTES Sec. 4): on a curve the shell needs a roll and a spin moment that
    a pendulum held in the plane of travel cannot supply (the continuous mode,
    :func:`~ros_sphere_robot.core.reference.continuous.plan_continuous`, leans it out of that
    plane and is exact). The corners of the polyline are replaced by G2 curves
    (:func:`~ros_sphere_robot.core.reference.curve.round_corners`); the whole path is one
    geometric-phase move along its arc length (``phi_des = S / R``, swings from ``limits``);
    the shell rolls without slip or spin along it (orientation integrated at
    ``sample_rate_hz``); the pendulum keeps the planned angle ``theta`` in the plane of travel
    (axis ``-cos(theta) z - sin(theta) t``).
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
    poly = start_polyline(start_state, vertices)
    _, lengths = polyline_segments(poly)
    if np.any(lengths <= 1e-12):
        raise PathError('polyline has a zero-length segment; validate the path first')
    R = params.shell_radius
    if planner is None:
        planner = GeometricPhasePlanner(HoopPendulum.from_sphere(params))
    ds = 5e-4
    s_tab, p_tab, psi_tab, kap_tab = round_corners(poly, options.corner_fraction,
                                                   options.max_corner_m, ds)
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
    q_start, branch, q2_offset = start_gimbal(start_state)
    z = np.array([0.0, 0.0, 1.0])

    def gimbal() -> FloatArray:
        e_p = -np.cos(theta)[:, None] * z - np.sin(theta)[:, None] * tv
        d = np.einsum('nji,nj->ni', quats_to_matrices(quat), e_p)
        q1_raw, q2 = gimbal_angles(branch, q2_offset, d)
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
