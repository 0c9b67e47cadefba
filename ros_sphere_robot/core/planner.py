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
Geometric-phase rest-to-rest planner for base-free reduced systems, with durations from limits.

Method (thesis Sec. 2.3.3; THESIS_NOTES Sec. 3)
-----------------------------------------------
For a system in the form ``theta_ddot = u``, ``phi_ddot = F(theta, theta_dot, u)``
(:mod:`ros_sphere_robot.core.reduced`) the base follows one closed swing::

    theta(t) = theta_m s(t / T),   s(x) = 25 sqrt(5) x^2 (1 - x)^2 (1 - 2 x)

``s`` is the second derivative of the regularised incomplete Beta function ``B(4, 4, x)``
(eqs. (2.35)-(2.36), with the sign of (2.35) corrected) normalised to a peak of 1 at
``x = (1 - 1/sqrt(5)) / 2``. ``s`` is odd about ``T/2`` and ``F`` is odd in ``(theta, u)``
and even in ``theta_dot``, so the swing ends with ``phi_dot(T) = 0`` for every amplitude, and
the geometric phase is the scalar quadrature (no ODE solve)::

    phi(T) = int_0^T (T - t) F(theta, theta_dot, theta_ddot) dt

evaluated with fixed Gauss-Legendre nodes. ``theta_m`` solves ``phi(T) = phi_des`` on the
*first rising branch* of ``|phi(T)|`` versus ``|theta_m|`` (the curve rises, peaks, then falls
when the pendulum swings past about 100 degrees): a vectorised scan over amplitudes brackets the
root before the first maximum, then safeguarded Newton steps (analytic derivative) polish it.
The maximum of that branch is the *reach* ``phi_max(T)``; a ``phi_des`` beyond it raises
:class:`~ros_sphere_robot.core.errors.UnreachableError` stating the reach and the shortest
feasible duration. Small moves reduce to the linear closed form (2.33)-(2.34):
``theta_m = 7.5132 phi_des / (a T^2)``. The cost reported is that of eq. (2.30) with
``u = theta_ddot``: ``J = 1/2 int u^2 dt = theta_m^2 int_0^1 s''(x)^2 dx / (2 T^3)``.

Performance: for the closed-form systems of :mod:`ros_sphere_robot.core.reduced` (those whose
``fibre_jet`` is not redefined) ``F`` and the quadratures run in compiled kernels
(:mod:`ros_sphere_robot.core._planner_kernels`, numba, ``cache=True``): the scan stops as soon
as it brackets the root, one phase evaluation costs ~1 us, the dense sampling grid ~20 us. Any
other :class:`~ros_sphere_robot.core.reduced.BaseFibreSystem` uses the vectorised NumPy
``fibre_jet`` with the same nodes and formulas.

The optimised swing (``shape='optimised'``, our extension)
--------------------------------------------------------
The B(4, 4) swing is the minimum-effort solution of the *linearised* system; far from it
(70 % of the reach and more) it costs up to ~6 % more effort than the nonlinear optimum
(docs/tables.md). The optimised swing widens the family to the odd rest-to-rest swings of
degree 11::

    theta(t) = sum_{j=0}^{3} c_j b_j(x),   b_j(x) = 25 sqrt(5) x^2 (1 - x)^2 L_{2j+1}(1 - 2 x)

(``L_n`` Legendre polynomials; ``b_0 = s``, so the B(4, 4) swing is ``c = (theta_m, 0, 0, 0)``).
Every member is odd about ``T/2``, so ``phi_dot(T) = 0`` still holds identically and
``phi(T)`` is the same half-node quadrature. ``c`` minimises ``J = 1/2 c^T Q c`` subject to
``phi(T) = phi_des``: Newton's method on the KKT conditions with the exact Hessian of
``phi(T)``, compiled, started from the B(4, 4) root (so it continues the first branch). The
result is accepted only when it converged, costs less than the B(4, 4) swing and stays within
the amplitude cap; otherwise the plan is the B(4, 4) swing (``RestToRestPlan.shape`` says
which). The reach and the shortest duration stay those of the B(4, 4) swing. With limits, the
duration is chosen for the B(4, 4) swing and the optimised swing is used at that duration when
it respects the limits too. Needs the compiled ``F`` (the closed-form systems).

Amplitudes are capped at ``pi`` for the hoop-pendulum (pendulum upright) and at 80 % of the
admissible base range for the cart-pole and the ballbot (``|theta| < pi/2``), our choice.

Durations from limits
---------------------
:class:`PlanLimits` holds the user's limits (maximum swing, physical input, speed, duration);
:meth:`GeometricPhasePlanner.plan_with_limits` picks the shortest duration that respects them
and splits a move into several equal rest-to-rest swings when one cannot fit in the maximum
duration. A fixed duration per swing stays possible.

Time ``t`` is an argument everywhere; outside ``[0, T]`` a plan holds rest (at ``phi = 0``
before, ``phi = phi_des`` after).
"""

from __future__ import annotations

from dataclasses import dataclass, field
import functools
import math
from typing import Callable

import numpy as np
from numpy.polynomial import polynomial as npoly
from numpy.typing import ArrayLike, NDArray

from ros_sphere_robot.core import _planner_kernels as _kernels
from ros_sphere_robot.core.errors import (ConvergenceError, InvalidInputError, ParameterError,
                                          UnreachableError)
from ros_sphere_robot.core.parameters import check_fields, param
from ros_sphere_robot.core.reduced import BaseFibreSystem
from scipy.optimize import brentq

__all__ = ['GeometricPhasePlanner', 'RestToRestPlan', 'PlanSample', 'PlanLimits', 'Reach',
           'swing_shape', 'swing_basis', 'LINEAR_GAIN', 'SWING_PEAK', 'SWING_SHAPES']

FloatArray = NDArray[np.float64]

#: Normalisation of ``s``: ``s = B_ddot(4, 4, x) T^2 / 420 * SHAPE_SCALE``.
_SHAPE_SCALE = 25.0 * math.sqrt(5.0)
#: ``theta_m = LINEAR_GAIN phi_des / (a T^2)`` for small moves (= 420 / (25 sqrt 5)).
LINEAR_GAIN = 420.0 / _SHAPE_SCALE
#: Normalised time of the swing's peak ``s = 1``.
SWING_PEAK = 0.5 * (1.0 - 1.0 / math.sqrt(5.0))
#: Swing shapes of :class:`GeometricPhasePlanner`: the thesis's B(4, 4) swing, the optimised one.
SWING_SHAPES = ('beta44', 'optimised')
#: Number of basis swings ``b_j`` of the optimised shape.
N_BASIS = 4

_N_QUAD = 96          # Gauss-Legendre nodes on [0, 1] for phi(T) (converged to ~1e-13)
_N_SCAN = 17          # amplitudes in the branch scan
_N_PANELS = 96        # panels of the dense grid used by RestToRestPlan.sample
_N_PANEL_QUAD = 6     # Gauss-Legendre nodes per panel
_MAX_NEWTON = 40      # KKT Newton iterations of the optimised swing (2-4 are typical)
_N_PEAK_SCAN = 64     # scan points of the optimised swing's peak over [0, T/2]
_HOOP_CAP = math.pi
_RESTRICTED_CAP_FRACTION = 0.8


def swing_shape(x: ArrayLike) -> tuple[FloatArray, FloatArray, FloatArray, FloatArray]:
    """
    Return the normalised swing shape ``s(x)`` and its first three derivatives in ``x``.

    Parameters
    ----------
    x : array_like
        Normalised time ``t / T`` (not clipped).

    Returns
    -------
    s, s1, s2, s3 : ndarray
        ``s = 25 sqrt(5) x^2 (1 - x)^2 (1 - 2 x)`` (peak 1 at :data:`SWING_PEAK`) and its
        derivatives ``ds/dx``, ``d2s/dx2``, ``d3s/dx3``.

    """
    xx = np.asarray(x, dtype=float)
    # Factored with y = x (1 - x) and z = 1 - 2 x (y' = z, z' = -2): exact zeros at the ends.
    y = xx * (1.0 - xx)
    z = 1.0 - 2.0 * xx
    z2 = z * z
    c = _SHAPE_SCALE
    return (c * y * y * z, c * y * (2.0 * z2 - 2.0 * y), c * z * (2.0 * z2 - 12.0 * y),
            c * (24.0 * y - 24.0 * z2))


def _basis_factors() -> FloatArray:
    """Return the monomial coefficients in ``x`` of ``R_j = 25 sqrt(5) L_{2j+1}(1 - 2 x)``."""
    z = npoly.Polynomial([1.0, -2.0])
    out = np.zeros((N_BASIS, 2 * N_BASIS))
    for j in range(N_BASIS):
        leg = np.polynomial.Legendre.basis(2 * j + 1).convert(kind=npoly.Polynomial)
        coef = (_SHAPE_SCALE * leg(z)).coef
        out[j, :coef.size] = coef
    return out


#: ``theta = x^2 (1 - x)^2 R(x)`` with ``R = c @ _BASIS_R`` (monomial coefficients in ``x``).
_BASIS_R = _basis_factors()


def _swing_polys(rc: FloatArray) -> tuple[FloatArray, ...]:
    """Return the monomial coefficients of ``R`` and of its first three derivatives."""
    out = [np.asarray(rc, dtype=float)]
    for _ in range(3):
        c = out[-1]
        out.append(c[1:] * np.arange(1.0, c.size) if c.size > 1 else np.zeros(1))
    return tuple(out)


def _odd_swing(rcs: tuple[FloatArray, ...], x: FloatArray,
               third: bool = True) -> tuple[FloatArray, ...]:
    """
    Return ``theta = y^2 R(x)`` and its ``x``-derivatives up to the third (``y = x (1 - x)``).

    ``rcs`` is :func:`_swing_polys` of ``R``; without ``third`` only up to the second.
    """
    r, r1, r2 = (npoly.polyval(x, c) for c in rcs[:3])
    y = x * (1.0 - x)
    z = 1.0 - 2.0 * x
    w = z * z - 2.0 * y
    out = (y * y * r, 2.0 * y * z * r + y * y * r1, 2.0 * w * r + 4.0 * y * z * r1 + y * y * r2)
    if not third:
        return out
    r3 = npoly.polyval(x, rcs[3])
    return out + (-12.0 * z * r + 6.0 * w * r1 + 6.0 * y * z * r2 + y * y * r3,)


def swing_basis(x: ArrayLike) -> FloatArray:
    """
    Return the basis swings ``b_j(x)`` of the optimised shape and their ``x``-derivatives.

    ``b_j(x) = 25 sqrt(5) x^2 (1 - x)^2 L_{2j+1}(1 - 2 x)``, ``j = 0 .. N_BASIS - 1``
    (``L_n`` the Legendre polynomials): odd about ``x = 1/2``, zero with zero slope at both
    ends; ``b_0`` is the B(4, 4) swing ``s`` of :func:`swing_shape`.

    Parameters
    ----------
    x : array_like
        Normalised time ``t / T``.

    Returns
    -------
    ndarray, shape (N_BASIS, 4) + shape of x
        ``out[j, d]`` is the ``d``-th derivative of ``b_j`` in ``x`` (``d = 0 .. 3``).

    """
    xx = np.asarray(x, dtype=float)
    return np.stack([np.stack(_odd_swing(_swing_polys(_BASIS_R[j]), xx))
                     for j in range(N_BASIS)])


def _gauss(n: int) -> tuple[FloatArray, FloatArray]:
    x, w = np.polynomial.legendre.leggauss(n)
    return 0.5 * (x + 1.0), 0.5 * w


# Nodes for phi(T): by the odd symmetry F(1 - x) = -F(x), the pair (x, 1 - x) contributes
# w (1 - 2 x) F(x), so only the lower half of the symmetric node set is evaluated.
_QX, _QW = _gauss(_N_QUAD)
_HALF = _QX < 0.5
_HX = _QX[_HALF]
_HW_PHI = _QW[_HALF] * (1.0 - 2.0 * _HX)
_HB = np.ascontiguousarray(swing_basis(_HX)[:, :3, :])     # (N_BASIS, 3, half nodes)
_H0, _H1, _H2 = (np.ascontiguousarray(v) for v in _HB[0])  # the B(4, 4) swing s, s', s''
# Gram matrix int_0^1 b_j'' b_k'' dx: J = c^T _GRAM c / (2 T^3). Gauss-Legendre with 32 nodes
# is exact for these degree-18 integrands (the monomial form would lose digits to cancellation).
_GX, _GW = _gauss(32)
_GB2 = swing_basis(_GX)[:, 2, :]
_GRAM = (_GB2 * _GW) @ _GB2.T
_S2_SQUARED_INTEGRAL = float(_GRAM[0, 0])   # int_0^1 s''^2 dx = 12500 / 7

# Septic Hermite interpolation on a panel: p(s) = sum c_j s^j with p, p', p'', p''' given at
# s = 0 and s = 1 (derivatives in s). _HERMITE maps [y0, y0', y0'', y0''', y1, ...] to c.
_HERMITE = np.linalg.inv(np.array(
    [[math.factorial(j) / math.factorial(j - k) * (0.0 ** (j - k) if j > k else 1.0)
      if j >= k else 0.0 for j in range(8)] for k in range(4)]
    + [[math.factorial(j) / math.factorial(j - k) if j >= k else 0.0 for j in range(8)]
       for k in range(4)]))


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
        ``'beta44'`` (the thesis's swing) or ``'optimised'`` (module docstring).
    coefficients : tuple of float
        ``c`` of ``theta(t) = sum_j c_j b_j(t/T)`` (:func:`swing_basis`) [rad];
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


@dataclass(frozen=True)
class PlanLimits:
    """
    Limits from which the planner chooses swing durations (ROS parameters of the generator).

    A zero for ``max_torque_nm``, ``max_speed_mps``, ``max_swing_rate_rad_s`` or
    ``max_duration_s`` means "no limit";
    ``fixed_duration_s > 0`` imposes the duration of every swing (splitting into several swings
    still happens when one cannot reach or respect the limits).
    """

    max_swing_rad: float = param(1.2, unit='rad', low=0.01, high=math.pi,
                                 description='Maximum base swing |theta| (pendulum angle from '
                                             'the vertical).')
    max_torque_nm: float = param(0.0, unit='N m', low=0.0, high=1e4,
                                 description='Maximum |physical input| along a swing (the '
                                             'motor torque tau1; a force in N for a cart); 0: '
                                             'no limit.')
    max_speed_mps: float = param(0.0, unit='m/s', low=0.0, high=100.0,
                                 description='Maximum speed R |phi_dot| of the shell centre; '
                                             '0: no limit.')
    max_swing_rate_rad_s: float = param(0.0, unit='rad/s', low=0.0, high=1000.0,
                                        description='Maximum base rate |theta_dot| (the '
                                                    "pendulum's angular rate; a short move "
                                                    'is otherwise a fast swing); 0: no '
                                                    'limit.')
    min_duration_s: float = param(0.2, unit='s', low=0.01, high=100.0,
                                  description='Shortest swing duration considered.')
    max_duration_s: float = param(0.0, unit='s', low=0.0, high=1000.0,
                                  description='Longest duration of one swing; longer moves are '
                                              'split into equal swings; 0: no limit.')
    fixed_duration_s: float = param(0.0, unit='s', low=0.0, high=1000.0,
                                    description='Duration of every swing; 0: choose the '
                                                'shortest that respects the limits.')
    max_swings: int = param(32, unit='-', low=1, high=10000,
                            description='Most rest-to-rest swings one segment may be split '
                                        'into.')
    duration_resolution_s: float = param(1e-3, unit='s', low=1e-6, high=1.0,
                                         description='Resolution of the chosen duration.')

    def __post_init__(self) -> None:
        check_fields(self)
        if 0.0 < self.max_duration_s < self.min_duration_s:
            raise ParameterError(f'PlanLimits.max_duration_s = {self.max_duration_s} s is '
                                 f'below min_duration_s = {self.min_duration_s} s')


class GeometricPhasePlanner:
    """
    Geometric-phase rest-to-rest planner for one reduced system (module docstring).

    Parameters
    ----------
    system : BaseFibreSystem
        Hoop-pendulum, cart-pole, planar ballbot, ...
    amplitude_cap : float, optional
        Largest ``|theta_m|`` considered [rad]. Default: ``pi`` for an unrestricted base, else
        80 % of ``system.base_limit``.
    shape : str
        ``'beta44'`` (default: the thesis's B(4, 4) swing) or ``'optimised'`` (the
        minimum-effort odd swing of degree 11; module docstring).

    Raises
    ------
    InvalidInputError
        ``system`` is not a :class:`BaseFibreSystem`, or the cap is out of range.
    ParameterError
        Unknown ``shape``, or ``'optimised'`` for a system without the compiled ``F``.

    """

    def __init__(self, system: BaseFibreSystem, amplitude_cap: float | None = None,
                 shape: str = 'beta44') -> None:
        if not isinstance(system, BaseFibreSystem):
            raise InvalidInputError(f'system must be a BaseFibreSystem, got {type(system)}')
        default = (_HOOP_CAP if not math.isfinite(system.base_limit)
                   else _RESTRICTED_CAP_FRACTION * system.base_limit)
        cap = default if amplitude_cap is None else float(amplitude_cap)
        if not (0.0 < cap <= min(system.base_limit, _HOOP_CAP)):
            raise InvalidInputError(f'amplitude_cap = {cap} rad must lie in (0, '
                                    f'{min(system.base_limit, _HOOP_CAP):.6g}]')
        self.system = system
        self.amplitude_cap = cap
        self._sign_a = 1.0 if system.a >= 0.0 else -1.0
        self._reach_cache: dict[float, Reach] = {}
        # Compiled F of the closed-form systems (None: the vectorised NumPy fibre_jet).
        self._kernel = system._kernel_spec()
        self.shape = _check_shape(shape, self._kernel, system)

    # -- the scalar map theta_m -> phi(T) -------------------------------------------------
    def _phase(self, m: FloatArray, T: float) -> tuple[FloatArray, FloatArray]:
        """Return ``phi(T)`` and ``d phi(T) / d theta_m`` for amplitudes ``m`` (any shape)."""
        if self._kernel is not None:
            arr = np.asarray(m, dtype=float)
            kind, par = self._kernel
            G, dG = _kernels.phase_many(kind, par, np.ascontiguousarray(arr.ravel()), T,
                                        _H0, _H1, _H2, _HW_PHI)
            return G.reshape(arr.shape), dG.reshape(arr.shape)
        mm = np.asarray(m, dtype=float)[..., None]
        th = mm * _H0
        thd = mm * (_H1 / T)
        u = mm * (_H2 / T ** 2)
        F, F_th, F_thd, F_u = self.system.fibre_jet(th, thd, u)
        dF = F_th * _H0 + F_thd * (_H1 / T) + F_u * (_H2 / T ** 2)
        T2 = T * T
        return T2 * (F @ _HW_PHI), T2 * (dF @ _HW_PHI)

    def phase(self, theta_m: ArrayLike, duration: float) -> FloatArray:
        """
        Return the geometric phase ``phi(T)`` of swings of amplitude ``theta_m`` (vectorised).

        Parameters
        ----------
        theta_m : array_like
            Signed amplitudes [rad].
        duration : float
            Swing duration T [s].

        Returns
        -------
        ndarray
            ``phi(T) = int_0^T (T - t) F dt`` [fibre unit], shape of ``theta_m``.

        """
        T = _check_duration(duration)
        return self._phase(np.asarray(theta_m, dtype=float), T)[0]

    def _scan(self, T: float) -> tuple[FloatArray, FloatArray, FloatArray]:
        """
        Return ``(m, G(m), G'(m))`` on the amplitude grid, ``G(m) = phi(T; sign(a) m)``.

        ``G`` is positive and rising for small ``m``; by the odd symmetry of ``F``,
        ``phi(T; -theta_m) = -phi(T; theta_m)``, so one branch serves both directions.
        """
        grid = np.linspace(0.0, self.amplitude_cap, _N_SCAN)
        G, dG = self._phase(self._sign_a * grid, T)
        return grid, G, self._sign_a * dG

    def _G(self, m: float, T: float) -> tuple[float, float]:
        if self._kernel is not None:
            kind, par = self._kernel
            val, der = _kernels.phase(kind, par, self._sign_a * m, T, _H0, _H1, _H2, _HW_PHI)
            return val, self._sign_a * der
        val, der = self._phase(np.array(self._sign_a * m), T)
        return float(val), self._sign_a * float(der)

    def _first_max(self, T: float, grid: FloatArray, G: FloatArray,
                   dG: FloatArray) -> tuple[int, float, float, bool]:
        """Return (index of the first grid point past the max, m*, G(m*), capped)."""
        falling = np.nonzero(dG[1:] <= 0.0)[0]
        if falling.size == 0:
            return grid.size, float(grid[-1]), float(G[-1]), True
        i = int(falling[0]) + 1
        lo, hi = float(grid[i - 1]), float(grid[i])
        m_star = _brent_root(lambda m: self._G(m, T)[1], lo, hi, float(dG[i - 1]),
                             float(dG[i]), 1e-13)
        return i, m_star, self._G(m_star, T)[0], False

    def reach(self, duration: float) -> Reach:
        """
        Return the reach of one swing of duration ``duration`` (cached per duration).

        Parameters
        ----------
        duration : float
            Swing duration T [s].

        Returns
        -------
        Reach
            ``phi_max``: the maximum of ``|phi(T)|`` on the first rising branch, and where.

        """
        T = _check_duration(duration)
        hit = self._reach_cache.get(T)
        if hit is not None:
            return hit
        grid, G, dG = self._scan(T)
        _, m_star, g_star, capped = self._first_max(T, grid, G, dG)
        out = Reach(duration=T, phi_max=g_star, theta_m=m_star, capped=capped)
        if len(self._reach_cache) > 256:
            self._reach_cache.clear()
        self._reach_cache[T] = out
        return out

    def shortest_duration(self, phi_des: float) -> float:
        """
        Return the shortest duration whose reach covers ``|phi_des|`` (one swing) [s].

        Parameters
        ----------
        phi_des : float
            Fibre displacement [rad or m].

        Returns
        -------
        float
            ``T_min`` with ``phi_max(T_min) = |phi_des|`` (to 1e-9 relative).

        """
        y = abs(_check_finite('phi_des', phi_des))
        if y == 0.0:
            return 0.0
        lo = 0.5
        while self.reach(lo).phi_max >= y:
            lo *= 0.5
            if lo < 1e-6:
                return lo
        hi = 2.0 * lo
        while self.reach(hi).phi_max < y:
            lo, hi = hi, 2.0 * hi
            if hi > 1e6:
                raise UnreachableError(f'phi_des = {phi_des:.6g} is out of reach for any '
                                       f'duration below 1e6 s')

        def excess(logt: float) -> float:
            return math.log(self.reach(math.exp(logt)).phi_max / y)

        llo, lhi = math.log(lo), math.log(hi)
        root = _brent_root(excess, llo, lhi, excess(llo), excess(lhi), 1e-10)
        self._reach_cache.clear()  # the search filled it with one-off durations
        return math.exp(root) * (1.0 + 1e-9)

    # -- planning ------------------------------------------------------------------------
    def solve_amplitude(self, phi_des: float, duration: float) -> float:
        """
        Return the signed amplitude ``theta_m`` with ``phi(T) = phi_des`` on the first branch.

        Parameters
        ----------
        phi_des : float
            Fibre displacement [rad or m].
        duration : float
            Swing duration T [s].

        Returns
        -------
        float
            ``theta_m`` [rad], ``|phi(T) - phi_des| <= 1e-12 max(1, |phi_des|)``.

        Raises
        ------
        UnreachableError
            ``|phi_des|`` exceeds the reach of a swing of this duration; the message states
            the reach and the shortest feasible duration.
        ConvergenceError
            The polishing iteration failed (not observed).

        """
        phi_des = _check_finite('phi_des', phi_des)
        T = _check_duration(duration)
        if phi_des == 0.0:
            return 0.0
        out_sign = math.copysign(1.0, phi_des) * self._sign_a
        y = abs(phi_des)
        bracket = self._bracket_compiled if self._kernel is not None else self._bracket
        lo, hi, g_lo, g_hi, d_lo, d_hi = bracket(phi_des, T, y)
        if y >= g_hi:
            return out_sign * hi

        def residual(m: float) -> tuple[float, float]:
            val, der = self._G(m, T)
            return val - y, der

        start = _hermite_root(lo, hi, g_lo - y, g_hi - y, d_lo, d_hi)
        m = _newton_bracketed(residual, lo, hi, g_lo - y, g_hi - y, 1e-12 * max(1.0, y),
                              start)
        return out_sign * m

    def _bracket_compiled(self, phi_des: float, T: float,
                          y: float) -> tuple[float, float, float, float, float, float]:
        """Bracket of the root by the compiled scan (stops as soon as it brackets)."""
        kind, par = self._kernel
        status, lo, hi, g_lo, g_hi, d_lo, d_hi = _kernels.scan_bracket(
            kind, par, self._sign_a, self.amplitude_cap, _N_SCAN, y, T, _H0, _H1, _H2,
            _HW_PHI)
        if status == 0:
            return lo, hi, g_lo, g_hi, d_lo, d_hi
        if status == 1:
            # [lo, hi] holds the first maximum: the root lies between lo and the maximum.
            m_star = _brent_root(lambda m: self._G(m, T)[1], lo, hi, d_lo, d_hi, 1e-13)
            g_star = self._G(m_star, T)[0]
        else:
            m_star, g_star = hi, g_hi
        if y > g_star * (1.0 + 1e-12):
            self._raise_unreachable(phi_des, T, g_star)
        return lo, m_star, g_lo, g_star, d_lo, 0.0

    def _bracket(self, phi_des: float, T: float,
                 y: float) -> tuple[float, float, float, float, float, float]:
        """Bracket of the root on the first rising branch by the vectorised scan."""
        grid, G, dG = self._scan(T)
        falling = np.nonzero(dG[1:] <= 0.0)[0]
        i_max = int(falling[0]) + 1 if falling.size else grid.size
        above = np.nonzero(G[:i_max] >= y)[0]
        if above.size:
            j = int(above[0])
            lo, hi, g_lo, g_hi = float(grid[j - 1]), float(grid[j]), float(G[j - 1]), \
                float(G[j])
            return lo, hi, g_lo, g_hi, float(dG[j - 1]), float(dG[j])
        # The root, if any, lies between the last rising grid point and the first maximum.
        _, m_star, g_star, _ = self._first_max(T, grid, G, dG)
        if y > g_star * (1.0 + 1e-12):
            self._raise_unreachable(phi_des, T, g_star)
        k = i_max - 1
        return float(grid[k]), m_star, float(G[k]), g_star, float(dG[k]), 0.0

    def _raise_unreachable(self, phi_des: float, T: float, g_star: float) -> None:
        t_min = self.shortest_duration(phi_des)
        raise UnreachableError(
            f'{self.system.name}: |phi_des| = {abs(phi_des):.6g} {self.system.fibre_unit} is '
            f'beyond the reach phi_max = {g_star:.6g} {self.system.fibre_unit} of one swing of '
            f'T = {T:.6g} s; the shortest feasible duration is T = {t_min:.6g} s (or split '
            f'the move into several swings)')

    def plan(self, phi_des: float, duration: float, shape: str | None = None) -> RestToRestPlan:
        """
        Plan one rest-to-rest swing ``phi: 0 -> phi_des`` in ``duration`` seconds.

        Parameters
        ----------
        phi_des : float
            Fibre displacement [rad for the hoop/ballbot, m for the cart-pole]. The robot's
            travel is ``R phi_des`` (THESIS_NOTES Sec. 1.5).
        duration : float
            Swing duration T [s].
        shape : str, optional
            ``'beta44'`` or ``'optimised'``; default: the planner's ``shape``. An optimised
            swing that does not converge, costs more or passes the amplitude cap is replaced
            by the B(4, 4) swing (the plan's ``shape`` says which).

        Returns
        -------
        RestToRestPlan
            With ``theta_m``, ``cost`` and a vectorised ``sample(t)``.

        Raises
        ------
        UnreachableError
            Beyond the reach (the message gives the reach and the shortest duration).
        InvalidInputError
            Non-finite ``phi_des`` or a non-positive duration.
        ParameterError
            The system lacks the parity of ``F`` (the swing would not end at rest), or an
            unknown or unavailable ``shape``.

        """
        T = _check_duration(duration)
        phi_des = _check_finite('phi_des', phi_des)
        shape = self.shape if shape is None else _check_shape(shape, self._kernel, self.system)
        m = self.solve_amplitude(phi_des, T)
        if shape == 'optimised' and m != 0.0:
            plan = self._build_optimised(phi_des, T, m)
            if plan is not None:
                return plan
        return self._build(phi_des, T, m)

    def _build(self, phi_des: float, T: float, m: float) -> RestToRestPlan:
        """Return the B(4, 4) swing of amplitude ``m``."""
        rc = m * _BASIS_R[0, :2]  # R = 25 sqrt(5) m (1 - 2 x)
        cost = _beta_cost(m, T)
        coefficients = (m,) + (0.0,) * (N_BASIS - 1)
        return self._finish(phi_des, T, m, cost, 'beta44', coefficients, rc)

    def _build_optimised(self, phi_des: float, T: float, m: float) -> RestToRestPlan | None:
        """Return the optimised swing started from the B(4, 4) root ``m`` (None: rejected)."""
        kind, par = self._kernel
        c0 = np.zeros(N_BASIS)
        c0[0] = m
        try:
            status, c = _kernels.optimise_swing(kind, par, c0, T, _HB, _HW_PHI, _GRAM, phi_des,
                                                1e-12 * max(1.0, abs(phi_des)), _MAX_NEWTON)
        except np.linalg.LinAlgError:  # a singular KKT matrix
            return None
        if status != 0:
            return None
        cost = 0.5 * float(c @ _GRAM @ c) / T ** 3
        if not cost < _beta_cost(m, T):
            return None
        rc = c @ _BASIS_R
        peak = _kernels.swing_peak(rc, _N_PEAK_SCAN)
        if abs(peak) > self.amplitude_cap:
            return None
        return self._finish(phi_des, T, peak, cost, 'optimised', tuple(float(v) for v in c), rc)

    def _finish(self, phi_des: float, T: float, m: float, cost: float, shape: str,
                coefficients: tuple[float, ...], rc: FloatArray) -> RestToRestPlan:
        if self._kernel is not None:
            kind, par = self._kernel
            phi_end, phi_dot_end, coeffs = _kernels.dense_grid(
                kind, par, np.ascontiguousarray(rc), T, _N_PANELS, _PX, _PW, _QX, _QW,
                _HERMITE)
        else:
            phi_end, phi_dot_end, coeffs = _dense_grid(self.system, rc, T)
        if abs(phi_dot_end) * T > 1e-8 * max(1.0, abs(phi_end)):
            raise ParameterError(
                f'{self.system.name}: phi_dot(T) = {phi_dot_end:.3g} after a swing; the fibre '
                f'acceleration F must be odd in (theta, u) and even in theta_dot')
        return RestToRestPlan(system=self.system, phi_des=phi_des, duration=T, theta_m=m,
                              cost=cost, phi_end=phi_end, phi_dot_end=phi_dot_end,
                              shape=shape, coefficients=coefficients, _rc=rc, _coeffs=coeffs)

    def linear_plan_amplitude(self, phi_des: float, duration: float) -> float:
        """Return the linear closed-form amplitude ``7.5132 phi_des / (a T^2)`` (2.34) [rad]."""
        T = _check_duration(duration)
        return LINEAR_GAIN * float(phi_des) / (self.system.a * T * T)

    # -- durations from limits -----------------------------------------------------------
    def _feasible(self, phi: float, T: float, limits: PlanLimits) -> RestToRestPlan | None:
        """Return the B(4, 4) swing at ``T`` when it respects the limits (None: infeasible)."""
        try:
            plan = self._build(phi, T, self.solve_amplitude(phi, T))
        except UnreachableError:
            return None
        return plan if _within(plan, limits) else None

    def _upgrade(self, plan: RestToRestPlan, limits: PlanLimits) -> RestToRestPlan:
        """Return the optimised swing of a chosen B(4, 4) swing when it respects the limits."""
        if self.shape != 'optimised' or plan.theta_m == 0.0:
            return plan
        better = self._build_optimised(plan.phi_des, plan.duration, plan.theta_m)
        return better if better is not None and _within(better, limits) else plan

    def _swing_bound(self, y: float, max_swing: float, t_lo: float) -> float | None:
        """Shortest T >= t_lo at which |theta_m| = max_swing reaches y (None: not bounding)."""
        m = min(max_swing, self.amplitude_cap)

        def gap(T: float) -> float:
            return self._G(m, T)[0] - y

        g_lo = gap(t_lo)
        if g_lo >= 0.0:
            T = t_lo
        else:
            lo, hi = t_lo, t_lo
            for _ in range(40):
                hi = 2.0 * hi
                g_hi = gap(hi)
                if g_hi >= 0.0:
                    break
                lo, g_lo = hi, g_hi
            else:
                return None
            T = _brent_root(gap, lo, hi, g_lo, g_hi, 1e-12) * (1.0 + 1e-9)
        # Only a bound when max_swing lies on the rising branch at that duration.
        return T if self._G(m, T)[1] > 0.0 else None

    def _shortest_feasible(self, phi: float, limits: PlanLimits, t_max: float,
                           quantum: float) -> RestToRestPlan | None:
        """
        Shortest-duration feasible swing for ``phi`` with ``T <= t_max`` (inf: none).

        With ``quantum > 0`` the duration is the next multiple of it (``t_max`` is one):
        feasibility is monotone in ``T``, so the longer swing respects the limits too.
        """
        plan = self._shortest_unquantised(phi, limits, t_max)
        if plan is None or quantum <= 0.0:
            return plan
        T = quantum * math.ceil(plan.duration / quantum - 1e-9)
        return plan if T == plan.duration else self._feasible(phi, T, limits)

    def _shortest_unquantised(self, phi: float, limits: PlanLimits,
                              t_max: float) -> RestToRestPlan | None:
        lo = limits.min_duration_s
        # The swing limit alone gives the shortest duration in closed form (one scalar root):
        # the T at which the amplitude max_swing_rad produces exactly |phi|.
        t_swing = self._swing_bound(abs(phi), limits.max_swing_rad, lo)
        if t_swing is not None:
            lo = max(lo, min(t_swing, t_max))
        best = self._feasible(phi, lo, limits)
        if best is not None:
            return best
        hi = lo
        plan_hi = None
        while plan_hi is None:
            hi = min(2.0 * hi, t_max)
            plan_hi = self._feasible(phi, hi, limits)
            if plan_hi is None:
                if hi >= t_max:
                    return None
                lo = hi
        # Bisection: lo infeasible, hi feasible (feasibility is monotone in T for these
        # limits: swing, input and speed all shrink as the swing slows down).
        while hi - lo > limits.duration_resolution_s:
            mid = 0.5 * (lo + hi)
            plan_mid = self._feasible(phi, mid, limits)
            if plan_mid is None:
                lo = mid
            else:
                hi, plan_hi = mid, plan_mid
        return plan_hi

    def plan_with_limits(self, phi_des: float, limits: PlanLimits,
                         quantum: float = 0.0) -> list[RestToRestPlan]:
        """
        Plan ``phi: 0 -> phi_des`` as the fewest, shortest rest-to-rest swings within limits.

        One swing of the shortest duration that respects ``limits`` when possible; with
        ``max_duration_s`` set (or ``fixed_duration_s``) and one swing unable to fit, the move
        is split into ``n`` equal swings of ``phi_des / n`` (the smallest such ``n``), each of
        the shortest admissible duration. Chain them by offsetting ``phi`` by the swings done.

        Parameters
        ----------
        phi_des : float
            Fibre displacement [rad or m].
        limits : PlanLimits
            The limits.
        quantum : float
            Chosen durations are multiples of this [s] (0: any), so that swings start and end
            on a fixed-rate consumer's sample grid; ``max_duration_s`` is rounded down to
            one. A ``fixed_duration_s`` is kept as given.

        Returns
        -------
        list of RestToRestPlan
            ``n >= 1`` identical swings; a zero move gives one rest swing of
            ``min_duration_s`` (or ``fixed_duration_s``).

        Raises
        ------
        UnreachableError
            When even ``max_swings`` swings cannot respect the limits, or the limits cannot be
            met by one swing of any duration (e.g. a swing limit far below need at any T).

        """
        phi_des = _check_finite('phi_des', phi_des)
        if not isinstance(limits, PlanLimits):
            raise InvalidInputError(f'limits must be a PlanLimits, got {type(limits)}')
        fixed = limits.fixed_duration_s
        if phi_des == 0.0:
            T0 = fixed if fixed > 0.0 else limits.min_duration_s
            return [self._build(0.0, T0, 0.0)]
        quantum = float(quantum)
        if not (math.isfinite(quantum) and quantum >= 0.0):
            raise InvalidInputError(f'quantum must be finite and >= 0, got {quantum!r}')
        t_max = limits.max_duration_s if limits.max_duration_s > 0.0 else math.inf
        if quantum > 0.0 and math.isfinite(t_max):
            t_max = quantum * math.floor(t_max / quantum + 1e-9)
        if fixed <= 0.0 and not math.isfinite(t_max):
            plan = self._shortest_feasible(phi_des, limits, t_max, quantum)
            if plan is not None:
                return [self._upgrade(plan, limits)]
        else:
            # Smallest swing count n whose swings phi_des / n fit at the longest admissible
            # duration (feasibility is monotone in n), by doubling then bisection.
            t_check = fixed if fixed > 0.0 else t_max
            n_max = limits.max_swings
            tried: dict[int, RestToRestPlan | None] = {}

            def fits(n: int) -> RestToRestPlan | None:
                if n not in tried:
                    tried[n] = (self._feasible(phi_des / n, t_check, limits)
                                if fixed > 0.0 or t_check >= limits.min_duration_s else None)
                return tried[n]

            first = fits(1)
            n_ok: int | None = 1 if first is not None else None
            if n_ok is None:
                lo_n, hi_n = 1, 2
                while hi_n <= n_max and fits(hi_n) is None:
                    lo_n, hi_n = hi_n, 2 * hi_n
                hi_n = min(hi_n, n_max)
                if hi_n > lo_n and fits(hi_n) is not None:
                    while hi_n - lo_n > 1:
                        mid = (lo_n + hi_n) // 2
                        if fits(mid) is None:
                            lo_n = mid
                        else:
                            hi_n = mid
                    n_ok = hi_n
            if n_ok is not None:
                phi = phi_des / n_ok
                plan = (fits(n_ok) if fixed > 0.0
                        else self._shortest_feasible(phi, limits, t_max, quantum))
                if plan is not None:
                    return [self._upgrade(plan, limits)] * n_ok
        what = (f'fixed duration {fixed:.6g} s' if fixed > 0.0
                else f'maximum duration {t_max:.6g} s' if math.isfinite(t_max)
                else 'any duration')
        raise UnreachableError(
            f'{self.system.name}: phi_des = {phi_des:.6g} {self.system.fibre_unit} cannot be '
            f'planned within {limits.max_swings} swing(s) of {what} under the limits '
            f'(swing <= {limits.max_swing_rad:.6g} rad, input <= {limits.max_torque_nm:.6g}, '
            f'speed <= {limits.max_speed_mps:.6g} m/s; 0 = none); one swing of T = '
            f'{self.shortest_duration(phi_des):.6g} s would reach it')


# Dense-grid nodes (normalised time): per-panel Gauss-Legendre nodes, the panel knots, and the
# full symmetric node set of phi(T); all evaluated by one vectorised fibre_jet call per plan.
_PX, _PW = _gauss(_N_PANEL_QUAD)
_GRID_X = np.concatenate([
    ((np.arange(_N_PANELS)[:, None] + _PX[None, :]) / _N_PANELS).ravel(),
    np.linspace(0.0, 1.0, _N_PANELS + 1), _QX])
_N_PQ = _N_PANELS * _N_PANEL_QUAD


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


def _beta_cost(m: float, T: float) -> float:
    """Return ``J = 1/2 int u^2 dt`` of the B(4, 4) swing of amplitude ``m`` and duration ``T``."""
    return 0.5 * m * m * _S2_SQUARED_INTEGRAL / T ** 3


def _check_shape(shape: str, kernel: tuple[int, FloatArray] | None,
                 system: BaseFibreSystem) -> str:
    """Return ``shape`` when it is known and available for ``system``."""
    if shape not in SWING_SHAPES:
        raise ParameterError(f'shape = {shape!r} is not one of {", ".join(SWING_SHAPES)}')
    if shape == 'optimised' and kernel is None:
        raise ParameterError(f"{system.name}: shape = 'optimised' needs the compiled fibre "
                             f'acceleration of the closed-form systems (hoop-pendulum, planar '
                             f'ballbot, cart-pole)')
    return shape


def _within(plan: RestToRestPlan, limits: PlanLimits) -> bool:
    """Whether a plan respects the swing, swing-rate, input and speed limits."""
    if plan.peak_swing > limits.max_swing_rad:
        return False
    if limits.max_swing_rate_rad_s > 0.0 \
            and plan.peak_swing_rate() > limits.max_swing_rate_rad_s:
        return False
    if limits.max_torque_nm > 0.0 or limits.max_speed_mps > 0.0:
        peak_input, peak_speed = plan.peaks()
        if limits.max_torque_nm > 0.0 and peak_input > limits.max_torque_nm:
            return False
        if limits.max_speed_mps > 0.0 and peak_speed > limits.max_speed_mps:
            return False
    return True


def _check_duration(duration: float) -> float:
    T = float(duration)
    if not (math.isfinite(T) and T > 0.0):
        raise InvalidInputError(f'duration must be a positive finite number of seconds, got '
                                f'{duration!r}')
    return T


def _check_finite(name: str, value: float) -> float:
    v = float(value)
    if not math.isfinite(v):
        raise InvalidInputError(f'{name} must be finite, got {value!r}')
    return v


def _brent_root(fun: Callable[[float], float], lo: float, hi: float, f_lo: float, f_hi: float,
                xtol: float) -> float:
    """
    Brent's method on a sign-changing bracket (scipy's brentq).

    The known end values only short-cut an exact root at an end and check the sign change;
    brentq evaluates the two ends again.
    """
    if f_lo == 0.0:
        return lo
    if f_hi == 0.0:
        return hi
    if f_lo * f_hi > 0.0:
        raise ConvergenceError(f'root bracket [{lo:.6g}, {hi:.6g}] does not change sign')
    return float(brentq(fun, lo, hi, xtol=xtol, rtol=4.0 * np.finfo(float).eps, maxiter=200))


def _hermite_root(lo: float, hi: float, r_lo: float, r_hi: float, d_lo: float,
                  d_hi: float) -> float:
    """Root in ``[lo, hi]`` of the cubic Hermite interpolant of an increasing residual."""
    h = hi - lo
    # p(s) = r_lo H00 + h d_lo H10 + r_hi H01 + h d_hi H11, s in [0, 1]; Newton on p from
    # the secant point (p is monotone enough on a bracket of a rising branch).
    s = -r_lo / (r_hi - r_lo) if r_hi != r_lo else 0.5
    for _ in range(8):
        s2, s3 = s * s, s * s * s
        p = (r_lo * (2 * s3 - 3 * s2 + 1) + h * d_lo * (s3 - 2 * s2 + s)
             + r_hi * (-2 * s3 + 3 * s2) + h * d_hi * (s3 - s2))
        dp = (r_lo * (6 * s2 - 6 * s) + h * d_lo * (3 * s2 - 4 * s + 1)
              + r_hi * (-6 * s2 + 6 * s) + h * d_hi * (3 * s2 - 2 * s))
        if dp <= 0.0:
            break
        s_new = min(1.0, max(0.0, s - p / dp))
        if abs(s_new - s) < 1e-14:
            s = s_new
            break
        s = s_new
    return lo + s * h


def _newton_bracketed(fun: Callable[[float], tuple[float, float]], lo: float, hi: float,
                      r_lo: float, r_hi: float, ftol: float, start: float) -> float:
    """Safeguarded Newton (rtsafe) for an increasing residual with ``r_lo < 0 <= r_hi``."""
    if r_hi == 0.0:
        return hi
    x = start if lo < start < hi else lo - r_lo * (hi - lo) / (r_hi - r_lo)
    for _ in range(60):
        r, d = fun(x)
        if abs(r) <= ftol:
            return x
        if r < 0.0:
            lo = x
        else:
            hi = x
        x_new = x - r / d if d > 0.0 else 0.5 * (lo + hi)
        if not (lo < x_new < hi):
            x_new = 0.5 * (lo + hi)
        if abs(x_new - x) <= 1e-15 * max(1.0, abs(x)):
            return x_new
        x = x_new
    raise ConvergenceError(f'theta_m iteration did not converge in [{lo:.6g}, {hi:.6g}]')
