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
Geometric-phase rest-to-rest planner for base-free reduced systems.

Conventions
-----------
A system has the form ``theta_ddot = u``, ``phi_ddot = F(theta, theta_dot, u)``
(:mod:`ros_sphere_robot.core.reduced`): ``theta`` the actuated base [rad], ``phi`` the fibre
[rad, or m for a cart]. A swing lasts ``T`` [s] and moves ``phi: 0 -> phi_des`` from rest to
rest; amplitudes ``theta_m`` are signed [rad]. Time ``t`` is an argument everywhere; outside
``[0, T]`` a plan holds rest (:mod:`ros_sphere_robot.core.planner.plan`).

Method (thesis Sec. 2.3.3; THESIS_NOTES Sec. 3)
-----------------------------------------------
The base follows one closed swing ``theta(t) = theta_m s(t / T)`` (the B(4, 4) swing,
:mod:`ros_sphere_robot.core.planner.swing`). ``s`` is odd about ``T/2`` and ``F`` is odd in
``(theta, u)`` and even in ``theta_dot``, so the swing ends with ``phi_dot(T) = 0`` for every
amplitude, and the geometric phase is the scalar quadrature (no ODE solve)::

    phi(T) = int_0^T (T - t) F(theta, theta_dot, theta_ddot) dt

evaluated with fixed Gauss-Legendre nodes (:mod:`ros_sphere_robot.core.planner.quadrature`).
``theta_m`` solves ``phi(T) = phi_des`` on the *first rising branch* of ``|phi(T)|`` versus
``|theta_m|`` (the curve rises, peaks, then falls when the pendulum swings past about 100
degrees): a vectorised scan over amplitudes brackets the root before the first maximum, then
safeguarded Newton steps (analytic derivative) polish it
(:mod:`ros_sphere_robot.core.planner.roots`). The maximum of that branch is the *reach*
``phi_max(T)``; a ``phi_des`` beyond it raises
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
degree 11, ``theta = sum_j c_j b_j(t / T)`` (:func:`~ros_sphere_robot.core.planner.swing.
swing_basis`). Every member is odd about ``T/2``, so ``phi_dot(T) = 0`` still holds
identically and ``phi(T)`` is the same half-node quadrature. ``c`` minimises
``J = 1/2 c^T Q c`` subject to ``phi(T) = phi_des``: Newton's method on the KKT conditions with
the exact Hessian of ``phi(T)``, compiled, started from the B(4, 4) root (so it continues the
first branch). The result is accepted only when it converged, costs less than the B(4, 4) swing
and stays within the amplitude cap; otherwise the plan is the B(4, 4) swing
(``RestToRestPlan.shape`` says which). The reach and the shortest duration stay those of the
B(4, 4) swing. Needs the compiled ``F`` (the closed-form systems).

Amplitudes are capped at ``pi`` for the hoop-pendulum (pendulum upright) and at 80 % of the
admissible base range for the cart-pole and the ballbot (``|theta| < pi/2``), our choice.
Durations from limits: :meth:`GeometricPhasePlanner.plan_with_limits`
(:mod:`ros_sphere_robot.core.planner.durations`).
"""

from __future__ import annotations

import math

import numpy as np
from numpy.typing import ArrayLike, NDArray

from ros_sphere_robot.core import _planner_kernels as _kernels
from ros_sphere_robot.core.errors import InvalidInputError, ParameterError, UnreachableError
from ros_sphere_robot.core.planner.durations import PlanLimits, swings_within_limits
from ros_sphere_robot.core.planner.plan import _dense_grid, Reach, RestToRestPlan
from ros_sphere_robot.core.planner.quadrature import (_GRAM, _H0, _H1, _H2, _HB, _HERMITE,
                                                      _HW_PHI, _N_PANELS, _PW, _PX, _QW, _QX,
                                                      _S2_SQUARED_INTEGRAL)
from ros_sphere_robot.core.planner.roots import brent_root, hermite_root, newton_bracketed
from ros_sphere_robot.core.planner.swing import _BASIS_R, LINEAR_GAIN, N_BASIS, SWING_SHAPES
from ros_sphere_robot.core.reduced import BaseFibreSystem

__all__ = ['GeometricPhasePlanner']

FloatArray = NDArray[np.float64]

_N_SCAN = 17          # amplitudes in the branch scan
_MAX_NEWTON = 40      # KKT Newton iterations of the optimised swing (2-4 are typical)
_N_PEAK_SCAN = 64     # scan points of the optimised swing's peak over [0, T/2]
_HOOP_CAP = math.pi
_RESTRICTED_CAP_FRACTION = 0.8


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
        m_star = brent_root(lambda m: self._G(m, T)[1], lo, hi, float(dG[i - 1]),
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
        root = brent_root(excess, llo, lhi, excess(llo), excess(lhi), 1e-10)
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

        start = hermite_root(lo, hi, g_lo - y, g_hi - y, d_lo, d_hi)
        m = newton_bracketed(residual, lo, hi, g_lo - y, g_hi - y, 1e-12 * max(1.0, y),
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
            m_star = brent_root(lambda m: self._G(m, T)[1], lo, hi, d_lo, d_hi, 1e-13)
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
        InvalidInputError
            Non-finite ``phi_des``, ``limits`` not a :class:`PlanLimits`, or a negative or
            non-finite ``quantum``.

        """
        phi_des = _check_finite('phi_des', phi_des)
        if not isinstance(limits, PlanLimits):
            raise InvalidInputError(f'limits must be a PlanLimits, got {type(limits)}')
        return swings_within_limits(self, phi_des, limits, quantum)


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
