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
Compiled kernels of the geometric-phase planner (numba, ``cache=True``; private module).

The fibre acceleration ``F(theta, theta_dot, u)`` of the reduced systems with a closed form
(:mod:`ros_sphere_robot.core.reduced`) is evaluated in flat scalar code selected by a kind:

* ``KIND_ROLLING`` (hoop-pendulum, planar ballbot), parameters
  ``(J_c, J_p, m_p, lam, R, g)``;
* ``KIND_CART`` (cart-pole), parameters ``(J_p / (m l), g)``.

The kernels mirror ``fibre_jet`` of those classes and the quadratures of
:mod:`ros_sphere_robot.core.planner` (same nodes, same formulas), so one phase evaluation costs
a few microseconds instead of a vectorised NumPy pass.
"""

from __future__ import annotations

import math

from numba import njit
import numpy as np
from numpy.typing import NDArray

FloatArray = NDArray[np.float64]

#: Hoop-pendulum algebra with a signed lever (hoop-pendulum, planar ballbot).
KIND_ROLLING = 0
#: Cart-pole with the pole hanging.
KIND_CART = 1


@njit(cache=True)
def _jet(kind: int, p: FloatArray, th: float, thd: float,
         u: float) -> tuple[float, float, float, float]:  # pragma: no cover
    """Return ``(F, F_theta, F_theta_dot, F_u)`` at one point."""
    if kind == KIND_ROLLING:
        J_c, J_p, m_p, lam, R, g = p[0], p[1], p[2], p[3], p[4], p[5]
        k = m_p * R * lam
        ml = m_p * lam
        c = math.cos(th)
        s = math.sin(th)
        inv = 1.0 / (J_c - k * c)
        q = g + R * thd * thd
        gain = (k * c - J_p) * inv
        F = gain * u - ml * s * q * inv
        F_th = -(ml * c * q + k * s * u + F * k * s) * inv
        F_thd = (-2.0 * ml * R) * s * thd * inv
        return F, F_th, F_thd, gain
    r, g = p[0], p[1]
    c = math.cos(th)
    s = math.sin(th)
    inv_c = 1.0 / c
    gain = -r * inv_c
    F = gain * u - g * s * inv_c
    F_th = -(g + r * u * s) * inv_c * inv_c
    return F, F_th, 0.0, gain


@njit(cache=True)
def phase(kind: int, p: FloatArray, m: float, T: float, h0: FloatArray, h1: FloatArray,
          h2: FloatArray, hw: FloatArray) -> tuple[float, float]:  # pragma: no cover
    """Return ``phi(T)`` and ``d phi(T) / d theta_m`` of one amplitude ``m`` (half nodes)."""
    inv_t = 1.0 / T
    inv_t2 = inv_t * inv_t
    acc = 0.0
    dacc = 0.0
    for i in range(h0.shape[0]):
        a1 = h1[i] * inv_t
        a2 = h2[i] * inv_t2
        F, F_th, F_thd, F_u = _jet(kind, p, m * h0[i], m * a1, m * a2)
        acc += F * hw[i]
        dacc += (F_th * h0[i] + F_thd * a1 + F_u * a2) * hw[i]
    T2 = T * T
    return T2 * acc, T2 * dacc


@njit(cache=True)
def phase_many(kind: int, p: FloatArray, ms: FloatArray, T: float, h0: FloatArray,
               h1: FloatArray, h2: FloatArray,
               hw: FloatArray) -> tuple[FloatArray, FloatArray]:  # pragma: no cover
    """Return ``phi(T)`` and its derivative for every amplitude of ``ms`` (1-D)."""
    n = ms.shape[0]
    G = np.empty(n)
    dG = np.empty(n)
    for j in range(n):
        G[j], dG[j] = phase(kind, p, ms[j], T, h0, h1, h2, hw)
    return G, dG


@njit(cache=True)
def _swing(rc: FloatArray, x: float) -> tuple[float, float, float, float]:  # pragma: no cover
    """
    Return ``theta`` and its first three ``x``-derivatives of ``theta = y^2 R(x)``.

    ``y = x (1 - x)``; ``R`` is the polynomial with monomial coefficients ``rc`` (ascending).
    """
    r = 0.0
    r1 = 0.0
    r2 = 0.0
    r3 = 0.0
    for j in range(rc.shape[0] - 1, -1, -1):
        r3 = r3 * x + 3.0 * r2
        r2 = r2 * x + 2.0 * r1
        r1 = r1 * x + r
        r = r * x + rc[j]
    y = x * (1.0 - x)
    z = 1.0 - 2.0 * x
    w = z * z - 2.0 * y
    return (y * y * r, 2.0 * y * z * r + y * y * r1,
            2.0 * w * r + 4.0 * y * z * r1 + y * y * r2,
            -12.0 * z * r + 6.0 * w * r1 + 6.0 * y * z * r2 + y * y * r3)


@njit(cache=True)
def _swing2(rc: FloatArray, x: float) -> tuple[float, float, float]:  # pragma: no cover
    """Return ``theta = y^2 R(x)`` and its first two ``x``-derivatives (see :func:`_swing`)."""
    r = 0.0
    r1 = 0.0
    r2 = 0.0
    for j in range(rc.shape[0] - 1, -1, -1):
        r2 = r2 * x + 2.0 * r1
        r1 = r1 * x + r
        r = r * x + rc[j]
    y = x * (1.0 - x)
    z = 1.0 - 2.0 * x
    return (y * y * r, 2.0 * y * z * r + y * y * r1,
            2.0 * (z * z - 2.0 * y) * r + 4.0 * y * z * r1 + y * y * r2)


@njit(cache=True)
def dense_grid(kind: int, p: FloatArray, rc: FloatArray, T: float, n_panels: int,
               px: FloatArray, pw: FloatArray, qx: FloatArray, qw: FloatArray,
               hermite: FloatArray) -> tuple[float, float, FloatArray]:  # pragma: no cover
    """
    Return ``phi(T)``, ``phi_dot(T)`` and the septic Hermite coefficients of ``phi``.

    The swing is ``theta = y^2 R(t / T)`` (:func:`_swing`, ``R`` from ``rc``). Same
    construction as ``planner._dense_grid``: cumulative Gauss-Legendre sums over the panels
    give ``phi`` and ``phi_dot`` at the knots, ``F`` and ``dF/dt`` are exact there, the full
    symmetric node set gives the reference values at ``T``.
    """
    inv_t = 1.0 / T
    inv_t2 = inv_t * inv_t
    inv_t3 = inv_t2 * inv_t
    # End quadratures (full node set).
    phi_end = 0.0
    phi_dot_end = 0.0
    for i in range(qx.shape[0]):
        x = qx[i]
        b0, b1, b2 = _swing2(rc, x)
        F = _jet(kind, p, b0, b1 * inv_t, b2 * inv_t2)[0]
        phi_end += F * qw[i] * (1.0 - x)
        phi_dot_end += F * qw[i]
    phi_end *= T * T
    phi_dot_end *= T
    n = n_panels
    h = T / n
    nq = px.shape[0]
    phi = np.zeros(n + 1)
    phi_dot = np.zeros(n + 1)
    phi_dd = np.empty(n + 1)
    phi_ddd = np.empty(n + 1)
    for k in range(n + 1):
        b0, b1, b2, b3 = _swing(rc, k / n)
        thd = b1 * inv_t
        u = b2 * inv_t2
        F, F_th, F_thd, F_u = _jet(kind, p, b0, thd, u)
        phi_dd[k] = F
        phi_ddd[k] = F_th * thd + F_thd * u + F_u * (b3 * inv_t3)
    pd = 0.0
    ph = 0.0
    for k in range(n):
        dphi = 0.0
        dmom = 0.0
        for i in range(nq):
            b0, b1, b2 = _swing2(rc, (k + px[i]) / n)
            F = _jet(kind, p, b0, b1 * inv_t, b2 * inv_t2)[0]
            dphi += F * pw[i]
            dmom += F * pw[i] * (1.0 - px[i])
        ph += pd * h + h * h * dmom
        pd += h * dphi
        phi[k + 1] = ph
        phi_dot[k + 1] = pd
    phi[n] = phi_end
    phi_dot[n] = phi_dot_end
    coeffs = np.empty((n, 8))
    yv = np.empty(8)
    h2 = h * h
    h3 = h2 * h
    for k in range(n):
        yv[0] = phi[k]
        yv[1] = h * phi_dot[k]
        yv[2] = h2 * phi_dd[k]
        yv[3] = h3 * phi_ddd[k]
        yv[4] = phi[k + 1]
        yv[5] = h * phi_dot[k + 1]
        yv[6] = h2 * phi_dd[k + 1]
        yv[7] = h3 * phi_ddd[k + 1]
        for j in range(8):
            acc = 0.0
            for i in range(8):
                acc += hermite[j, i] * yv[i]
            coeffs[k, j] = acc
    return phi_end, phi_dot_end, coeffs


@njit(cache=True)
def scan_bracket(kind: int, p: FloatArray, sign: float, cap: float, n_scan: int, y: float,
                 T: float, h0: FloatArray, h1: FloatArray, h2: FloatArray,
                 hw: FloatArray) -> tuple[int, float, float, float, float, float,
                                          float]:  # pragma: no cover
    """
    Scan ``G(m) = phi(T; sign m)`` on ``m = linspace(0, cap, n_scan)`` until it brackets.

    Stops at the first grid point ``j`` with ``G >= y`` before the first falling point
    (status 0), or at the first falling point ``i`` (``dG <= 0``, status 1); status 2: the
    whole grid rises below ``y``. Returns ``(status, m_lo, m_hi, G_lo, G_hi, dG_lo, dG_hi)``
    of the grid interval ending at the stop (the last interval for status 2), with ``G``
    and ``dG`` on the positive branch.
    """
    step = cap / (n_scan - 1)
    m_prev = 0.0
    g_prev = 0.0
    d_prev = 0.0
    for j in range(n_scan):
        m = cap if j == n_scan - 1 else j * step
        g, d = phase(kind, p, sign * m, T, h0, h1, h2, hw)
        d = sign * d
        if j >= 1 and d <= 0.0:
            return 1, m_prev, m, g_prev, g, d_prev, d
        if g >= y:
            return 0, m_prev, m, g_prev, g, d_prev, d
        m_prev, g_prev, d_prev = m, g, d
    return 2, m_prev, m_prev, g_prev, g_prev, d_prev, d_prev


@njit(cache=True)
def _jet2(kind: int, p: FloatArray, th: float, thd: float,
          u: float) -> tuple[float, float, float, float, float, float, float,
                             float]:  # pragma: no cover
    """
    Return ``F``, its gradient and its nonzero second derivatives at one point.

    ``(F, F_th, F_thd, F_u, F_th_th, F_th_thd, F_th_u, F_thd_thd)``; ``F`` is affine in ``u``
    and ``F_thd_u = 0`` for both kinds.
    """
    F, F_th, F_thd, gain = _jet(kind, p, th, thd, u)
    c = math.cos(th)
    s = math.sin(th)
    if kind == KIND_ROLLING:
        # F = N / D, N = (k c - J_p) u - ml s q, D = J_c - k c, q = g + R thd^2.
        J_c, m_p, lam, R, g = p[0], p[2], p[3], p[4], p[5]
        k = m_p * R * lam
        ml = m_p * lam
        inv = 1.0 / (J_c - k * c)
        q = g + R * thd * thd
        d_th = k * s                                    # D_theta
        F_th_th = ((-k * c * u + ml * s * q) - 2.0 * F_th * d_th - F * k * c) * inv
        F_th_thd = ((-2.0 * ml * R) * c * thd - F_thd * d_th) * inv
        F_th_u = (-k * s - gain * d_th) * inv
        F_thd_thd = (-2.0 * ml * R) * s * inv
        return F, F_th, F_thd, gain, F_th_th, F_th_thd, F_th_u, F_thd_thd
    # Cart-pole: F = -(r u + g s) / c.
    r, g = p[0], p[1]
    inv_c = 1.0 / c
    F_th_th = -(r * u * c * c + 2.0 * s * (g + r * u * s)) * inv_c * inv_c * inv_c
    F_th_u = -r * s * inv_c * inv_c
    return F, F_th, 0.0, gain, F_th_th, 0.0, F_th_u, 0.0


@njit(cache=True)
def phase_jet(kind: int, p: FloatArray, c: FloatArray, T: float, basis: FloatArray,
              hw: FloatArray, grad: FloatArray, hess: FloatArray) -> float:  # pragma: no cover
    """
    Return ``phi(T)`` of the swing ``theta = sum_j c_j b_j``; fill its gradient and Hessian.

    ``basis[j, d, i]`` is the ``d``-th ``x``-derivative (``d = 0, 1, 2``) of the odd basis
    swing ``b_j`` at the half node ``i``; ``hw`` are the half-node weights of
    ``phi(T) = T^2 int_0^1 (1 - x) F dx`` (odd ``F``).
    """
    nb = c.shape[0]
    inv_t = 1.0 / T
    inv_t2 = inv_t * inv_t
    T2 = T * T
    acc = 0.0
    v0 = np.empty(nb)
    v1 = np.empty(nb)
    v2 = np.empty(nb)
    for j in range(nb):
        grad[j] = 0.0
        for k in range(nb):
            hess[j, k] = 0.0
    for i in range(hw.shape[0]):
        th = 0.0
        thd = 0.0
        u = 0.0
        for j in range(nb):
            v0[j] = basis[j, 0, i]
            v1[j] = basis[j, 1, i] * inv_t
            v2[j] = basis[j, 2, i] * inv_t2
            th += c[j] * v0[j]
            thd += c[j] * v1[j]
            u += c[j] * v2[j]
        F, F_th, F_thd, F_u, F_tt, F_td, F_tu, F_dd = _jet2(kind, p, th, thd, u)
        w = hw[i] * T2
        acc += w * F
        for j in range(nb):
            grad[j] += w * (F_th * v0[j] + F_thd * v1[j] + F_u * v2[j])
            a0 = F_tt * v0[j] + F_td * v1[j] + F_tu * v2[j]
            a1 = F_td * v0[j] + F_dd * v1[j]
            a2 = F_tu * v0[j]
            for k in range(j + 1):
                hess[j, k] += w * (a0 * v0[k] + a1 * v1[k] + a2 * v2[k])
    for j in range(nb):
        for k in range(j):
            hess[k, j] = hess[j, k]
    return acc


@njit(cache=True)
def _merit(Qc: FloatArray, grad: FloatArray, lam: float, g: float, phi: float,
           scale_phi: float) -> float:  # pragma: no cover
    """Scaled KKT residual: relative stationarity plus relative constraint error."""
    r1 = Qc - lam * grad
    return math.sqrt(r1 @ r1) / math.sqrt(Qc @ Qc) + abs(g - phi) / scale_phi


@njit(cache=True)
def _converged(Qc: FloatArray, grad: FloatArray, lam: float, g: float, phi: float,
               ftol: float) -> bool:  # pragma: no cover
    """KKT point: the constraint to ``ftol`` and stationarity to 1e-10 relative."""
    r1 = Qc - lam * grad
    return abs(g - phi) <= ftol and math.sqrt(r1 @ r1) <= 1e-10 * math.sqrt(Qc @ Qc)


@njit(cache=True)
def optimise_swing(kind: int, p: FloatArray, c0: FloatArray, T: float, basis: FloatArray,
                   hw: FloatArray, gram: FloatArray, phi: float, ftol: float,
                   max_iter: int) -> tuple[int, FloatArray]:  # pragma: no cover
    """
    Minimise ``J = 1/2 c^T Q c`` over the odd swings ``sum_j c_j b_j`` with ``phi(T) = phi``.

    Newton's method on the KKT conditions ``Q c = lam grad phi(T)``, ``phi(T) = phi`` from
    the feasible start ``c0`` (the B(4, 4) swing), with the exact Hessian of ``phi(T)`` and a
    backtracking line search on the scaled KKT residual.
    ``gram[j, k] = int_0^1 b_j'' b_k'' dx`` (``Q = gram / T^3``). Returns ``(status, c)``:
    status 0 converged (constraint to ``ftol``, stationarity to 1e-10 relative), 1 not
    converged, 2 singular.
    """
    nb = c0.shape[0]
    Q = gram / (T * T * T)
    c = c0.copy()
    grad = np.empty(nb)
    hess = np.empty((nb, nb))
    g = phase_jet(kind, p, c, T, basis, hw, grad, hess)
    Qc = Q @ c
    lam = (grad @ Qc) / (grad @ grad)
    kkt = np.zeros((nb + 1, nb + 1))
    rhs = np.empty(nb + 1)
    scale_phi = max(1.0, abs(phi))

    m_now = _merit(Qc, grad, lam, g, phi, scale_phi)
    for _ in range(max_iter):
        if _converged(Qc, grad, lam, g, phi, ftol):
            return 0, c
        for j in range(nb):
            for k in range(nb):
                kkt[j, k] = Q[j, k] - lam * hess[j, k]
            kkt[j, nb] = -grad[j]
            kkt[nb, j] = grad[j]
            rhs[j] = lam * grad[j] - Qc[j]
        kkt[nb, nb] = 0.0
        rhs[nb] = phi - g
        step = np.linalg.solve(kkt, rhs)   # LinAlgError when singular (caught by the caller)
        if not np.all(np.isfinite(step)):
            return 2, c
        alpha = 1.0
        accepted = False
        for _ in range(12):
            c_try = c + alpha * step[:nb]
            lam_try = lam + alpha * step[nb]
            g_try = phase_jet(kind, p, c_try, T, basis, hw, grad, hess)
            Qc_try = Q @ c_try
            m_try = _merit(Qc_try, grad, lam_try, g_try, phi, scale_phi)
            if math.isfinite(m_try) and m_try < m_now:
                accepted = True
                break
            alpha *= 0.5
        if not accepted:
            # grad / hess now hold the last rejected trial: re-evaluate at the accepted point.
            g = phase_jet(kind, p, c, T, basis, hw, grad, hess)
            break
        c, lam, g, Qc, m_now = c_try, lam_try, g_try, Qc_try, m_try
    return (0 if _converged(Qc, grad, lam, g, phi, ftol) else 1), c


@njit(cache=True)
def swing_peak(rc: FloatArray, n: int) -> float:  # pragma: no cover
    """
    Return the signed ``theta`` of largest ``|theta|`` of the odd swing ``y^2 R(x)``.

    A scan of ``n`` points over ``[0, 1/2]`` (odd swing: the other half mirrors it), then
    bracketed Newton steps on ``theta' = 0`` about the best point.
    """
    best_x = 0.0
    best = 0.0
    for i in range(1, n + 1):
        x = 0.5 * i / n
        v = _swing2(rc, x)[0]
        if abs(v) > abs(best):
            best, best_x = v, x
    lo = max(0.0, best_x - 0.5 / n)
    hi = min(0.5, best_x + 0.5 / n)
    x = best_x
    for _ in range(30):
        _, d1, d2, _ = _swing(rc, x)
        if d2 == 0.0:
            break
        x_new = x - d1 / d2
        if not (lo <= x_new <= hi):
            break
        done = abs(x_new - x) < 1e-15
        x = x_new
        if done:
            break
    v = _swing(rc, x)[0]
    return v if abs(v) > abs(best) else best
