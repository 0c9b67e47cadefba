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
Minimum-effort optimal control of the reduced systems: the baseline of the planner.

Problem (thesis eqs. (2.28)-(2.30), nonlinear system (2.27))
------------------------------------------------------------
Minimise ``J = 1/2 int_0^T u^2 dt`` subject to ``theta_ddot = u``,
``phi_ddot = F(theta, theta_dot, u)`` (:mod:`ros_sphere_robot.core.reduced`) and the
rest-to-rest conditions ``theta = theta_dot = phi = phi_dot = 0`` at ``t = 0``,
``theta = theta_dot = phi_dot = 0``, ``phi = phi_des`` at ``t = T`` - the boundary conditions
of the geometric-phase planner, whose swings are therefore feasible and ``J_gp >= J_opt``.

Two methods
-----------
* ``'direct'`` (default): a global-polynomial (pseudospectral) transcription.
  ``theta(t) = x^2 (1 - x)^2 P(x)``, ``x = t / T``, with ``P`` a shifted-Legendre series of
  ``degree`` terms, so the four base boundary conditions hold identically. The fibre
  conditions are two quadratures, ``int_0^T F dt = 0`` and ``int_0^T (T - t) F dt = phi_des``
  (the fibre is base-free: no ODE solve), on fixed Gauss-Legendre nodes; the cost is an exact
  quadratic form. Solved by SLSQP with analytic Jacobians, seeded by the linear solution
  (2.34) (``P`` of degree 1), falling back to the geometric-phase swing (same form, a
  feasible point) when that fails. The optimum over this family converges spectrally as
  ``degree`` grows (``degree = 24`` agrees with 32 to ~3e-6 in ``J`` at worst, near the
  reach of the shortest hoop swing; usually to 1e-10).
* ``'pontryagin'``: the minimum principle as a two-point boundary-value problem solved by
  scipy's ``solve_bvp``. With costates ``lambda = (l1, l2, l3, l4)`` for
  ``(theta, theta_dot, phi, phi_dot)`` the Hamiltonian
  ``H = u^2/2 + l1 theta_dot + l2 u + l3 phi_dot + l4 F`` is quadratic in ``u`` (``F`` is
  affine in ``u``), so ``u = -(l2 + l4 F_u)`` and
  ``l1' = -l4 F_theta``, ``l2' = -l1 - l4 F_theta_dot``, ``l3' = 0``, ``l4' = -l3``;
  the running cost is a ninth state (``c' = u^2 / 2``, ``c(0) = 0``). Seeded by the
  minimum-effort solution of the linearised system (2.31)-(2.34), whose costates are
  ``l4 = -u_dd / a``, ``l3 = u_ddd / a``, ``l2 = -u - b l4``, ``l1 = u_d - b l3``; if that
  fails, by the geometric-phase swing, then by continuation in ``phi_des``. Much slower (fine
  meshes at tight tolerance): an independent cross-check of the direct method.

Both find the stationary point continued from the linear optimum; the tests check that they
agree and that ``J_opt <= J_gp``.
"""

from __future__ import annotations

from dataclasses import dataclass, field
import functools
import math
from typing import Any, Callable

import numpy as np
from numpy.polynomial import Legendre, Polynomial
from numpy.typing import ArrayLike, NDArray

from ros_sphere_robot.core.errors import ConvergenceError, InvalidInputError, ParameterError
from ros_sphere_robot.core.planner import _SHAPE_SCALE, GeometricPhasePlanner, swing_shape
from ros_sphere_robot.core.reduced import BaseFibreSystem
from scipy.integrate import solve_bvp
from scipy.optimize import minimize

__all__ = ['OptimalSolution', 'solve_minimum_effort', 'METHODS']

FloatArray = NDArray[np.float64]

METHODS = ('direct', 'pontryagin')
_N_QUAD = 96


@dataclass(frozen=True)
class OptimalSolution:
    """
    Minimum-effort rest-to-rest solution of a reduced system.

    Attributes
    ----------
    system : BaseFibreSystem
        The reduced system.
    phi_des : float
        Fibre displacement [rad or m].
    duration : float
        T [s].
    cost : float
        ``J_opt = 1/2 int u^2 dt`` [rad^2/s^3].
    method : str
        ``'direct'`` or ``'pontryagin'``.
    seed : str
        The seed that converged: ``'planner'``, ``'linear'`` or ``'continuation'``.
    size : int
        Polynomial degree (direct) or final mesh size (Pontryagin).
    phi_error : float
        ``|phi(T) - phi_des|`` of the solution (direct: by its quadrature).
    iterations : int
        Solver iterations.

    """

    system: BaseFibreSystem
    phi_des: float
    duration: float
    cost: float
    method: str
    seed: str
    size: int
    phi_error: float
    iterations: int
    _base: Callable[[FloatArray], tuple[FloatArray, FloatArray, FloatArray]] = field(
        repr=False, compare=False)

    def base(self, t: ArrayLike) -> tuple[FloatArray, FloatArray, FloatArray]:
        """
        Return the optimal base motion ``theta, theta_dot, u`` at times ``t`` in ``[0, T]``.

        Parameters
        ----------
        t : array_like
            Times [s] (clipped to ``[0, T]``).

        Returns
        -------
        theta, theta_dot, u : ndarray
            Shape of ``t`` [rad, rad/s, rad/s^2].

        """
        tt = np.clip(np.asarray(t, dtype=float), 0.0, self.duration)
        th, thd, u = self._base(tt.ravel())
        return th.reshape(tt.shape), thd.reshape(tt.shape), u.reshape(tt.shape)


def _check(phi_des: float, duration: float) -> tuple[float, float]:
    phi = float(phi_des)
    T = float(duration)
    if not math.isfinite(phi):
        raise InvalidInputError(f'phi_des must be finite, got {phi_des!r}')
    if not (math.isfinite(T) and T > 0.0):
        raise InvalidInputError(f'duration must be positive and finite, got {duration!r}')
    return phi, T


def solve_minimum_effort(system: BaseFibreSystem, phi_des: float, duration: float,
                         method: str = 'direct', degree: int = 24, tol: float = 1e-8,
                         max_nodes: int = 20000, seed: str = 'linear') -> OptimalSolution:
    """
    Solve the minimum-effort rest-to-rest problem of a reduced system (module docstring).

    Parameters
    ----------
    system : BaseFibreSystem
        Hoop-pendulum, cart-pole, planar ballbot...
    phi_des : float
        Fibre displacement [rad or m].
    duration : float
        T [s].
    method : str
        ``'direct'`` (pseudospectral, default) or ``'pontryagin'`` (``solve_bvp``).
    degree : int
        Number of Legendre terms of ``P`` (direct).
    tol : float
        ``solve_bvp`` collocation tolerance (Pontryagin).
    max_nodes : int
        Largest mesh ``solve_bvp`` may refine to (Pontryagin).
    seed : str
        First seed of the direct method: ``'linear'`` (the linear minimum-effort solution
        (2.34), default: the baseline does not rely on the planner) or ``'planner'`` (the
        geometric-phase swing); the other one is tried when the first fails.

    Returns
    -------
    OptimalSolution
        With ``cost = J_opt``.

    Raises
    ------
    InvalidInputError
        Non-finite ``phi_des`` or a non-positive duration.
    ParameterError
        Unknown method or a degree below 2.
    ConvergenceError
        The solver did not converge from any seed.

    """
    phi, T = _check(phi_des, duration)
    if method not in METHODS:
        raise ParameterError(f'method = {method!r} is not one of {", ".join(METHODS)}')
    if method == 'direct':
        if not (isinstance(degree, int) and degree >= 2):
            raise ParameterError(f'degree = {degree!r} must be an integer >= 2')
        if seed not in ('linear', 'planner'):
            raise ParameterError(f"seed = {seed!r} is not 'linear' or 'planner'")
        return _solve_direct(system, phi, T, degree, seed)
    return _solve_pontryagin(system, phi, T, tol, max_nodes)


# -- direct (pseudospectral) transcription --------------------------------------------------
@functools.lru_cache(maxsize=16)
def _basis(degree: int) -> tuple[FloatArray, FloatArray, FloatArray, tuple[Legendre, ...]]:
    """GL nodes/weights on [0, 1] and the basis x^2 (1-x)^2 L_k(2x-1), derivatives 0..2."""
    x, w = np.polynomial.legendre.leggauss(_N_QUAD)
    x, w = 0.5 * (x + 1.0), 0.5 * w
    bump = Polynomial([0.0, 0.0, 1.0, -2.0, 1.0]).convert(kind=Legendre, domain=[0.0, 1.0])
    polys = tuple(Legendre.basis(k, domain=[0.0, 1.0]) * bump for k in range(degree))
    B = np.empty((3, x.size, degree))
    for k, p in enumerate(polys):
        B[0, :, k] = p(x)
        B[1, :, k] = p.deriv()(x)
        B[2, :, k] = p.deriv(2)(x)
    for arr in (x, w, B):
        arr.setflags(write=False)
    return x, w, B, polys


def _solve_direct(system: BaseFibreSystem, phi: float, T: float, degree: int,
                  seed: str) -> OptimalSolution:
    x, w, B, polys = _basis(degree)
    B0, B1, B2 = B[0], B[1] / T, B[2] / T ** 2
    Q = (B2.T * (T * w)) @ B2                  # J = 1/2 c^T Q c exactly
    w_rate = T * w                             # int_0^T F dt
    w_phase = T * T * w * (1.0 - x)            # int_0^T (T - t) F dt
    if phi == 0.0:
        return _direct_solution(system, phi, T, np.zeros(degree), polys, 0.0, seed, 0)
    planner = GeometricPhasePlanner(system)
    c_scale = max(1.0, abs(phi))
    cache: dict[str, Any] = {'c': None}

    def jet(c: FloatArray) -> tuple[FloatArray, FloatArray]:
        if cache['c'] is None or not np.array_equal(cache['c'], c):
            F, F_th, F_thd, F_u = system.fibre_jet(B0 @ c, B1 @ c, B2 @ c)
            dF = F_th[:, None] * B0 + F_thd[:, None] * B1 + F_u[:, None] * B2
            cache.update(c=c.copy(), F=F, dF=dF)
        return cache['F'], cache['dF']

    def constraint(c: FloatArray) -> FloatArray:
        F, _ = jet(c)
        return np.array([w_rate @ F, w_phase @ F - phi]) / c_scale

    def constraint_jac(c: FloatArray) -> FloatArray:
        _, dF = jet(c)
        return np.vstack([w_rate @ dF, w_phase @ dF]) / c_scale

    messages = []
    for name in (seed, 'planner' if seed == 'linear' else 'linear'):
        if name == 'planner':
            try:
                amp = planner.solve_amplitude(phi, T)
            except ValueError as exc:  # beyond the planner's reach: no planner seed
                messages.append(f'planner seed: {exc}')
                continue
        else:
            amp = planner.linear_plan_amplitude(phi, T)
        # theta = amp s(x) = amp scale x^2 (1 - x)^2 (1 - 2 x) and 1 - 2 x = -L_1(2 x - 1).
        c0 = np.zeros(degree)
        c0[1] = -amp * _SHAPE_SCALE
        j_scale = max(0.5 * float(c0 @ Q @ c0), 1e-300)

        def objective(c: FloatArray, j_scale: float = j_scale) -> tuple[float, FloatArray]:
            Qc = Q @ c
            return 0.5 * float(c @ Qc) / j_scale, Qc / j_scale

        with np.errstate(all='ignore'):
            res = minimize(objective, c0, jac=True, method='SLSQP',
                           constraints=[{'type': 'eq', 'fun': constraint,
                                         'jac': constraint_jac}],
                           options={'ftol': 1e-15, 'maxiter': 400})
        c = np.asarray(res.x, dtype=float)
        err = float(np.max(np.abs(constraint(c)))) * c_scale if np.all(np.isfinite(c)) \
            else math.inf
        if res.success and err <= 1e-8 * c_scale:
            return _direct_solution(system, phi, T, c, polys, err, name, int(res.nit))
        messages.append(f'{name} seed: {res.message}, constraint error {err:.2e}')
    raise ConvergenceError(f'{system.name}: the direct minimum-effort solve for phi_des = '
                           f'{phi:.6g}, T = {T:.6g} s did not converge ({"; ".join(messages)})')


def _direct_solution(system: BaseFibreSystem, phi: float, T: float, c: FloatArray,
                     polys: tuple[Legendre, ...], err: float, seed: str,
                     nit: int) -> OptimalSolution:
    p = sum((ck * pk for ck, pk in zip(c, polys)), Legendre([0.0], domain=[0.0, 1.0]))
    dp, ddp = p.deriv(), p.deriv(2)
    cost = _square_integral(ddp) / (2.0 * T ** 3)

    def base(t: FloatArray) -> tuple[FloatArray, FloatArray, FloatArray]:
        xx = t / T
        return p(xx), dp(xx) / T, ddp(xx) / T ** 2

    return OptimalSolution(system=system, phi_des=phi, duration=T, cost=cost, method='direct',
                           seed=seed, size=len(polys), phi_error=err, iterations=nit,
                           _base=base)


def _square_integral(p: Legendre) -> float:
    """Return ``int_0^1 p(x)^2 dx`` exactly for a Legendre series on [0, 1]."""
    sq = p * p
    return float(sq.integ(lbnd=0.0)(1.0))


# -- Pontryagin BVP ------------------------------------------------------------------------
def _rhs(system: BaseFibreSystem) -> Callable[[FloatArray, FloatArray], FloatArray]:
    def fun(t: FloatArray, y: FloatArray) -> FloatArray:
        th, thd, _, phid, l1, l2, l3, l4, _ = y
        # F_u depends on theta only (F affine in u), so read it from the jet at u = 0.
        gain = system.fibre_jet(th, thd, 0.0 * th)[3]
        u = -(l2 + l4 * gain)
        F, F_th, F_thd, _ = system.fibre_jet(th, thd, u)
        return np.array([thd, u, phid, F, -l4 * F_th, -l1 - l4 * F_thd, 0.0 * l3, -l3,
                         0.5 * u * u])
    return fun


def _bc(phi_des: float) -> Callable[[FloatArray, FloatArray], FloatArray]:
    def bc(ya: FloatArray, yb: FloatArray) -> FloatArray:
        return np.array([ya[0], ya[1], ya[2], ya[3], ya[8], yb[0], yb[1], yb[2] - phi_des,
                         yb[3]])
    return bc


def _seed(system: BaseFibreSystem, phi_des: float, T: float, amplitude: float,
          t: FloatArray) -> FloatArray:
    """States and costates of a swing ``theta = amplitude s(t/T)`` (linear-optimal form)."""
    a, b = system.a, system.b
    x = t / T
    s0, s1, s2, s3 = swing_shape(x)
    s4 = 120.0 * _SHAPE_SCALE * (1.0 - 2.0 * x)
    s5 = -240.0 * _SHAPE_SCALE * np.ones_like(x)
    m = amplitude
    u, ud, udd, uddd = m * s2 / T**2, m * s3 / T**3, m * s4 / T**4, m * s5 / T**5
    bx = x**4 * (35.0 - 84.0 * x + 70.0 * x**2 - 20.0 * x**3)
    bdx = 140.0 * x**3 * (1.0 - x)**3
    phi = phi_des * bx + b * m * s0
    phid = phi_des * bdx / T + b * m * s1 / T
    l4 = -udd / a
    l3 = uddd / a
    l2 = -u - b * l4
    l1 = ud - b * l3
    cost = np.concatenate([[0.0], np.cumsum(0.5 * np.diff(t) * 0.5 * (u[1:]**2 + u[:-1]**2))])
    return np.array([m * s0, m * s1 / T, phi, phid, l1, l2, l3, l4, cost])


def _solve_pontryagin(system: BaseFibreSystem, phi: float, T: float, tol: float,
                      max_nodes: int) -> OptimalSolution:
    fun, bc = _rhs(system), _bc(phi)
    t = np.linspace(0.0, T, 101)

    def attempt(y0: FloatArray, mesh: FloatArray,
                target_bc: Callable[[FloatArray, FloatArray], FloatArray] = bc) -> Any:
        with np.errstate(all='ignore'):
            return solve_bvp(fun, target_bc, mesh, y0, tol=tol, max_nodes=max_nodes)

    planner = GeometricPhasePlanner(system)
    linear_amp = planner.linear_plan_amplitude(phi, T)
    res = attempt(_seed(system, phi, T, linear_amp, t), t)
    seed = 'linear'
    if res.status != 0:
        seed = 'planner'
        try:
            amp = planner.solve_amplitude(phi, T)
        except ValueError:
            amp = linear_amp
        res = attempt(_seed(system, phi, T, amp, t), t)
    if res.status != 0:
        # Continuation in phi_des from a small move, reusing each converged solution.
        seed = 'continuation'
        prev_x, prev_y = t, _seed(system, 0.1 * phi, T, 0.1 * linear_amp, t)
        res = None
        for frac in np.linspace(0.1, 1.0, 10):
            step = attempt(prev_y, prev_x, _bc(frac * phi))
            if step.status != 0:
                res = None
                break
            prev_x, prev_y, res = step.x, step.y, step
        if res is None:
            raise ConvergenceError(
                f'{system.name}: the minimum-effort BVP for phi_des = {phi:.6g}, '
                f'T = {T:.6g} s did not converge from any seed')
    sol = res.sol

    def base(tt: FloatArray) -> tuple[FloatArray, FloatArray, FloatArray]:
        y = sol(tt)
        gain = system.fibre_jet(y[0], y[1], 0.0 * y[0])[3]
        return y[0], y[1], -(y[5] + y[7] * gain)

    return OptimalSolution(system=system, phi_des=phi, duration=T, cost=float(sol(T)[8]),
                           method='pontryagin', seed=seed, size=int(res.x.size),
                           phi_error=abs(float(sol(T)[2]) - phi), iterations=int(res.niter),
                           _base=base)
