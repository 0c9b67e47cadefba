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
What the geometric-phase planner returns: plans of one swing, their samples, the reach.

Conventions
-----------
Time ``t`` [s] is counted from the start of the swing and is an argument everywhere; outside
``[0, T]`` a plan holds rest (``phi = 0`` before, ``phi = phi_des`` after; ``theta`` and all
rates zero). ``theta`` is the base [rad], ``phi`` the fibre [rad, or m for a cart], ``u =
theta_ddot`` [rad/s^2]. A plan is frozen; sampling is vectorised over ``t`` of any shape.

Sampling
--------
The base is analytic (``theta = y^2 R(t / T)``, :mod:`ros_sphere_robot.core.planner.swing`);
``phi`` and ``phi_dot`` come from a septic Hermite interpolant on 96 panels, built at plan time
from cumulative Gauss-Legendre sums of ``F`` with ``phi_ddot = F`` and ``phi_dddot = dF/dt``
exact at the knots (:func:`_dense_grid`, or its compiled twin ``_planner_kernels.dense_grid``);
``phi_ddot = F`` is evaluated exactly at the sample times.
"""

from __future__ import annotations

from dataclasses import dataclass, field
import functools

import numpy as np
from numpy.typing import ArrayLike, NDArray

from ros_sphere_robot.core.errors import InvalidInputError
from ros_sphere_robot.core.planner.quadrature import (_GRID_X, _HERMITE, _N_PANEL_QUAD,
                                                      _N_PANELS, _N_PQ, _PW, _PX, _QW, _QX)
from ros_sphere_robot.core.planner.swing import _odd_swing, _swing_polys
from ros_sphere_robot.core.reduced import BaseFibreSystem

__all__ = ['Reach', 'PlanSample', 'RestToRestPlan']

FloatArray = NDArray[np.float64]


@dataclass(frozen=True)
class Reach:
    """
    Reach of one swing of duration ``duration``.

    Attributes
    ----------
    duration : float
        Swing duration T [s].
    phi_max : float
        Largest ``|phi(T)|`` on the first rising branch [fibre unit].
    theta_m : float
        Amplitude ``|theta_m|`` at which it is attained [rad].
    capped : bool
        True when the branch still rises at the amplitude cap (the reach is set by the cap).

    """

    duration: float
    phi_max: float
    theta_m: float
    capped: bool


@dataclass(frozen=True)
class PlanSample:
    """
    Samples of a rest-to-rest plan at times ``t`` (arrays of the shape of ``t``).

    Attributes
    ----------
    theta, theta_dot, theta_ddot : ndarray
        Base angle [rad], rate [rad/s], acceleration ``u`` [rad/s^2].
    phi, phi_dot, phi_ddot : ndarray
        Fibre coordinate [rad or m] and its derivatives.
    physical_input : ndarray
        Motor torque [N m] (hoop: ``tau1`` of the straight-rolling robot) or cart force [N].

    """

    theta: FloatArray
    theta_dot: FloatArray
    theta_ddot: FloatArray
    phi: FloatArray
    phi_dot: FloatArray
    phi_ddot: FloatArray
    physical_input: FloatArray


@dataclass(frozen=True)
class RestToRestPlan:
    """
    One geometric-phase swing from rest at ``phi = 0`` to rest at ``phi = phi_des``.

    Attributes
    ----------
    system : BaseFibreSystem
        The reduced system planned for.
    phi_des : float
        Fibre displacement [rad or m].
    duration : float
        Swing duration T [s].
    theta_m : float
        Signed amplitude [rad]: the value of ``theta`` at its largest ``|theta|``. For the
        B(4, 4) swing ``theta(t) = theta_m s(t/T)``.
    cost : float
        ``J = 1/2 int_0^T u^2 dt`` with ``u = theta_ddot`` (eq. (2.30)) [rad^2/s^3].
    phi_end : float
        ``phi(T)`` by quadrature (equals ``phi_des`` to the solver tolerance).
    phi_dot_end : float
        ``phi_dot(T)`` by full-interval quadrature (zero by symmetry; a check).
    shape : str
        ``'beta44'`` (the thesis's swing) or ``'optimised'``
        (:mod:`ros_sphere_robot.core.planner.swing`).
    coefficients : tuple of float
        ``c`` of ``theta(t) = sum_j c_j b_j(t/T)``
        (:func:`~ros_sphere_robot.core.planner.swing.swing_basis`) [rad];
        ``(theta_m, 0, 0, 0)`` for the B(4, 4) swing.

    """

    system: BaseFibreSystem
    phi_des: float
    duration: float
    theta_m: float
    cost: float
    phi_end: float
    phi_dot_end: float
    shape: str
    coefficients: tuple[float, ...]
    _rc: FloatArray = field(repr=False, compare=False)
    _coeffs: FloatArray = field(repr=False, compare=False)

    @functools.cached_property
    def _rcs(self) -> tuple[FloatArray, ...]:
        # sample(t) runs on the controller's hot path: differentiate R once, on first use
        # (not at construction: the duration searches build many plans never sampled).
        return _swing_polys(self._rc)

    def base(self, t: ArrayLike) -> tuple[FloatArray, FloatArray, FloatArray, FloatArray]:
        """
        Return ``theta``, ``theta_dot``, ``theta_ddot`` and a mask of times inside ``[0, T]``.

        Parameters
        ----------
        t : array_like
            Times from the start of the swing [s].

        Returns
        -------
        theta, theta_dot, theta_ddot : ndarray
            Base motion (zero outside ``[0, T]``) [rad, rad/s, rad/s^2].
        inside : ndarray of bool
            ``0 <= t <= T``.

        """
        tt = np.asarray(t, dtype=float)
        T = self.duration
        inside = (tt >= 0.0) & (tt <= T)
        x = np.where(inside, tt / T, 0.0)
        b0, b1, b2 = _odd_swing(self._rcs, x, third=False)
        zero = np.zeros_like(x)
        return (np.where(inside, b0, zero), np.where(inside, b1 / T, zero),
                np.where(inside, b2 / T ** 2, zero), inside)

    def sample(self, t: ArrayLike) -> PlanSample:
        """
        Sample the plan at times ``t`` (vectorised; rest outside ``[0, T]``).

        The base is analytic; ``phi`` and ``phi_dot`` come from septic Hermite interpolation of
        a cumulative Gauss-Legendre integral of ``F`` precomputed at plan time (accurate to
        ~1e-12 relative); ``phi_ddot = F`` is exact. At ``t = 0`` and ``t = T`` the inside
        values are returned (``theta_ddot`` jumps there, as in the minimum-effort solution).

        Parameters
        ----------
        t : array_like
            Times from the start of the swing [s].

        Returns
        -------
        PlanSample
            Arrays of the shape of ``t``.

        Raises
        ------
        InvalidInputError
            When ``t`` holds NaN or Inf.

        """
        tt = np.asarray(t, dtype=float)
        if not np.all(np.isfinite(tt)):
            raise InvalidInputError('t must be finite')
        theta, theta_dot, theta_ddot, inside = self.base(tt)
        T = self.duration
        n = self._coeffs.shape[0]
        h = T / n
        tc = np.clip(tt, 0.0, T)
        idx = np.minimum((tc / h).astype(int), n - 1)
        s = tc / h - idx
        c = self._coeffs[idx]
        p = c[..., 7]
        dp = 7.0 * c[..., 7]
        for j in range(6, -1, -1):
            p = p * s + c[..., j]
            if j >= 1:
                dp = dp * s + j * c[..., j]
        phi = np.where(tt < 0.0, 0.0, np.where(tt > T, self.phi_end, p))
        phi_dot = np.where(inside, dp / h, 0.0)
        phi_ddot = np.where(inside, self.system.fibre_acceleration(theta, theta_dot, theta_ddot),
                            0.0)
        phys = np.where(inside, self.system.physical_input(theta, theta_dot, theta_ddot), 0.0)
        return PlanSample(theta=theta, theta_dot=theta_dot, theta_ddot=theta_ddot, phi=phi,
                          phi_dot=phi_dot, phi_ddot=phi_ddot, physical_input=phys)

    @property
    def peak_swing(self) -> float:
        """Largest ``|theta|`` of the swing [rad] (``|theta_m|``)."""
        return abs(self.theta_m)

    def peaks(self, n: int = 1025) -> tuple[float, float]:
        """
        Return the peak ``|physical input|`` and peak speed ``speed_scale |phi_dot|``.

        Parameters
        ----------
        n : int
            Number of uniform samples over ``[0, T]`` (the ends included).

        Returns
        -------
        peak_input : float
            [N m] or [N].
        peak_speed : float
            [m/s].

        """
        smp = self.sample(np.linspace(0.0, self.duration, n))
        return (float(np.max(np.abs(smp.physical_input))),
                float(self.system.speed_scale * np.max(np.abs(smp.phi_dot))))

    def peak_swing_rate(self, n: int = 1025) -> float:
        """Return the peak base rate ``|theta_dot|`` over ``n`` uniform samples [rad/s]."""
        smp = self.sample(np.linspace(0.0, self.duration, n))
        return float(np.max(np.abs(smp.theta_dot)))


def _dense_grid(system: BaseFibreSystem, rc: FloatArray,
                T: float) -> tuple[float, float, FloatArray]:
    """
    Return ``phi(T)``, ``phi_dot(T)`` and the septic Hermite coefficients of phi.

    The NumPy twin of ``_planner_kernels.dense_grid``: the swing is ``theta = y^2 R(t / T)``
    with ``R`` from ``rc`` (:func:`_odd_swing`).

    ``phi`` and ``phi_dot`` at the knots come from cumulative Gauss-Legendre sums over the
    panels; ``phi_ddot = F`` and ``phi_dddot = dF/dt`` are exact there.
    """
    n = _N_PANELS
    h = T / n
    s0, s1, s2, s3 = _odd_swing(_swing_polys(rc), _GRID_X)
    th, thd, u = s0, s1 / T, s2 / T ** 2
    F, F_th, F_thd, F_u = system.fibre_jet(th, thd, u)
    Fp = F[:_N_PQ].reshape(n, _N_PANEL_QUAD)
    kn = slice(_N_PQ, _N_PQ + n + 1)
    Fq = F[_N_PQ + n + 1:]
    phi_end = float(T * T * (Fq @ (_QW * (1.0 - _QX))))
    phi_dot_end = float(T * (Fq @ _QW))
    dphi = h * (Fp @ _PW)                               # int over the panel of F
    dmom = h * h * (Fp @ (_PW * (1.0 - _PX)))           # int (t_{k+1} - tau) F dtau
    phi_dot = np.concatenate([[0.0], np.cumsum(dphi)])
    phi = np.zeros(n + 1)
    phi[1:] = np.cumsum(phi_dot[:-1] * h + dmom)
    phi_dd = F[kn]
    phi_ddd = F_th[kn] * thd[kn] + F_thd[kn] * u[kn] + F_u[kn] * (s3[kn] / T ** 3)
    # The symmetric end quadratures are the reference values at T.
    phi[-1] = phi_end
    phi_dot[-1] = phi_dot_end
    y = np.stack([phi[:-1], h * phi_dot[:-1], h ** 2 * phi_dd[:-1], h ** 3 * phi_ddd[:-1],
                  phi[1:], h * phi_dot[1:], h ** 2 * phi_dd[1:], h ** 3 * phi_ddd[1:]], axis=1)
    return phi_end, phi_dot_end, y @ _HERMITE.T
