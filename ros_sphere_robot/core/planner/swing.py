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
Swing shapes of the geometric-phase planner: the thesis's B(4, 4) swing and the odd basis.

Conventions
-----------
``x = t / T`` is normalised time on ``[0, 1]`` (``T`` the swing duration [s]); derivatives are
taken in ``x`` (the ``d``-th one divided by ``T^d`` is the time derivative). A swing is the base
angle ``theta`` [rad] of one rest-to-rest move: odd about ``x = 1/2``, at rest with zero slope
at both ends. Internally a swing is ``theta = y^2 R(x)`` with ``y = x (1 - x)`` and ``R`` a
polynomial held as its monomial coefficients in ``x`` (lowest degree first).

The B(4, 4) swing (thesis Sec. 2.3.3)
-------------------------------------
::

    s(x) = 25 sqrt(5) x^2 (1 - x)^2 (1 - 2 x)

is the second derivative of the regularised incomplete Beta function ``B(4, 4, x)``
(eqs. (2.35)-(2.36), with the sign of (2.35) corrected) normalised to a peak of 1 at
:data:`SWING_PEAK` ``= (1 - 1/sqrt(5)) / 2``; ``theta(t) = theta_m s(t / T)``. Small moves
reduce to the linear closed form (2.33)-(2.34): ``theta_m = LINEAR_GAIN phi_des / (a T^2)``.

The optimised family (ours)
---------------------------
The odd rest-to-rest swings of degree 11::

    theta(t) = sum_{j=0}^{3} c_j b_j(x),   b_j(x) = 25 sqrt(5) x^2 (1 - x)^2 L_{2j+1}(1 - 2 x)

(``L_n`` Legendre polynomials; ``b_0 = s``, so the B(4, 4) swing is ``c = (theta_m, 0, 0, 0)``).
How the planner chooses ``c``: :mod:`ros_sphere_robot.core.planner.geometric_phase`.
"""

from __future__ import annotations

import math

import numpy as np
from numpy.polynomial import polynomial as npoly
from numpy.typing import ArrayLike, NDArray

__all__ = ['swing_shape', 'swing_basis', 'LINEAR_GAIN', 'SWING_PEAK', 'SWING_SHAPES', 'N_BASIS']

FloatArray = NDArray[np.float64]

#: Normalisation of ``s``: ``s = B_ddot(4, 4, x) T^2 / 420 * SHAPE_SCALE``.
_SHAPE_SCALE = 25.0 * math.sqrt(5.0)
#: ``theta_m = LINEAR_GAIN phi_des / (a T^2)`` for small moves (= 420 / (25 sqrt 5)).
LINEAR_GAIN = 420.0 / _SHAPE_SCALE
#: Normalised time of the swing's peak ``s = 1``.
SWING_PEAK = 0.5 * (1.0 - 1.0 / math.sqrt(5.0))
#: Swing shapes of the planner: the thesis's B(4, 4) swing, the optimised one.
SWING_SHAPES = ('beta44', 'optimised')
#: Number of basis swings ``b_j`` of the optimised shape.
N_BASIS = 4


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
