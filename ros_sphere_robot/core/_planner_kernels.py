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
def dense_grid(kind: int, p: FloatArray, m: float, T: float, n_panels: int, px: FloatArray,
               pw: FloatArray, qx: FloatArray, qw: FloatArray,
               hermite: FloatArray) -> tuple[float, float, FloatArray]:  # pragma: no cover
    """
    Return ``phi(T)``, ``phi_dot(T)`` and the septic Hermite coefficients of ``phi``.

    Same construction as ``planner._dense_grid``: cumulative Gauss-Legendre sums over the
    panels give ``phi`` and ``phi_dot`` at the knots, ``F`` and ``dF/dt`` are exact there,
    the full symmetric node set gives the reference values at ``T``.
    """
    c5 = 25.0 * math.sqrt(5.0)
    inv_t = 1.0 / T
    inv_t2 = inv_t * inv_t
    inv_t3 = inv_t2 * inv_t
    # End quadratures (full node set).
    phi_end = 0.0
    phi_dot_end = 0.0
    for i in range(qx.shape[0]):
        x = qx[i]
        y = x * (1.0 - x)
        z = 1.0 - 2.0 * x
        z2 = z * z
        F = _jet(kind, p, m * c5 * y * y * z, m * c5 * y * (2.0 * z2 - 2.0 * y) * inv_t,
                 m * c5 * z * (2.0 * z2 - 12.0 * y) * inv_t2)[0]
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
        x = k / n
        y = x * (1.0 - x)
        z = 1.0 - 2.0 * x
        z2 = z * z
        thd = m * c5 * y * (2.0 * z2 - 2.0 * y) * inv_t
        u = m * c5 * z * (2.0 * z2 - 12.0 * y) * inv_t2
        F, F_th, F_thd, F_u = _jet(kind, p, m * c5 * y * y * z, thd, u)
        phi_dd[k] = F
        phi_ddd[k] = F_th * thd + F_thd * u + F_u * (m * c5 * (24.0 * y - 24.0 * z2) * inv_t3)
    pd = 0.0
    ph = 0.0
    for k in range(n):
        dphi = 0.0
        dmom = 0.0
        for i in range(nq):
            x = (k + px[i]) / n
            y = x * (1.0 - x)
            z = 1.0 - 2.0 * x
            z2 = z * z
            F = _jet(kind, p, m * c5 * y * y * z, m * c5 * y * (2.0 * z2 - 2.0 * y) * inv_t,
                     m * c5 * z * (2.0 * z2 - 12.0 * y) * inv_t2)[0]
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
