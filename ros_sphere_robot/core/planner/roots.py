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
Scalar root finders of the geometric-phase planner (amplitudes, durations, maxima).

Conventions
-----------
Each finder works on a bracket ``[lo, hi]`` of one real variable whose residual values at both
ends are already known (the planner's scans computed them), so no end is evaluated twice
unless scipy does. :func:`hermite_root` and :func:`newton_bracketed` assume a residual that
increases on the bracket (the first rising branch of ``|phi(T)|`` versus ``|theta_m|``) and
take its derivative; :func:`brent_root` needs only a sign change. Tolerances are absolute in
the variable (``xtol``) or in the residual (``ftol``).
"""

from __future__ import annotations

from typing import Callable

import numpy as np

from ros_sphere_robot.core.errors import ConvergenceError
from scipy.optimize import brentq

__all__ = ['brent_root', 'hermite_root', 'newton_bracketed']


def brent_root(fun: Callable[[float], float], lo: float, hi: float, f_lo: float, f_hi: float,
               xtol: float) -> float:
    """
    Return a root of ``fun`` in a sign-changing bracket by Brent's method (scipy's brentq).

    The known end values only short-cut an exact root at an end and check the sign change;
    brentq evaluates the two ends again.

    Parameters
    ----------
    fun : callable
        ``fun(x) -> float``.
    lo, hi : float
        The bracket, ``lo < hi``.
    f_lo, f_hi : float
        ``fun(lo)`` and ``fun(hi)``, of opposite signs (or one of them zero).
    xtol : float
        Absolute tolerance on the root (brentq's ``xtol``; ``rtol`` is 4 machine epsilons).

    Returns
    -------
    float
        The root.

    Raises
    ------
    ConvergenceError
        The end values do not change sign.

    """
    if f_lo == 0.0:
        return lo
    if f_hi == 0.0:
        return hi
    if f_lo * f_hi > 0.0:
        raise ConvergenceError(f'root bracket [{lo:.6g}, {hi:.6g}] does not change sign')
    return float(brentq(fun, lo, hi, xtol=xtol, rtol=4.0 * np.finfo(float).eps, maxiter=200))


def hermite_root(lo: float, hi: float, r_lo: float, r_hi: float, d_lo: float,
                 d_hi: float) -> float:
    """
    Return the root in ``[lo, hi]`` of the cubic Hermite interpolant of an increasing residual.

    A cheap, accurate start for :func:`newton_bracketed` from the scan's end values alone.

    Parameters
    ----------
    lo, hi : float
        The bracket.
    r_lo, r_hi : float
        Residuals at the ends, ``r_lo < 0 <= r_hi``.
    d_lo, d_hi : float
        Their derivatives.

    Returns
    -------
    float
        The interpolant's root (clipped to the bracket).

    """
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


def newton_bracketed(fun: Callable[[float], tuple[float, float]], lo: float, hi: float,
                     r_lo: float, r_hi: float, ftol: float, start: float) -> float:
    """
    Return the root of an increasing residual by safeguarded Newton steps (rtsafe).

    A Newton step that leaves the shrinking bracket, or a non-positive derivative, is replaced
    by bisection.

    Parameters
    ----------
    fun : callable
        ``fun(x) -> (residual, derivative)``.
    lo, hi : float
        The bracket.
    r_lo, r_hi : float
        Residuals at the ends, ``r_lo < 0 <= r_hi``.
    ftol : float
        Stop when ``|residual| <= ftol``.
    start : float
        First iterate (the secant point when it lies outside ``(lo, hi)``).

    Returns
    -------
    float
        The root.

    Raises
    ------
    ConvergenceError
        No convergence in 60 iterations.

    """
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
