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
Fixed nodes and matrices of the planner's quadratures and of a plan's interpolant.

Conventions
-----------
Nodes are in normalised time ``x = t / T`` on ``[0, 1]`` and weights sum to 1 there (times
``T`` for an integral over time). Everything is computed once, at import. The compiled kernels
(:mod:`ros_sphere_robot.core._planner_kernels`) and the NumPy path of the planner take these
same arrays, so both evaluate the same formulas. All names are package-private.

* Phase nodes: ``phi(T) = T^2 int_0^1 (1 - x) F dx`` by 96 Gauss-Legendre nodes (converged to
  ~1e-13). By the odd symmetry ``F(1 - x) = -F(x)`` along a swing, the pair ``(x, 1 - x)``
  contributes ``w (1 - 2 x) F(x)``, so only the lower half of the nodes is evaluated
  (``_HX`` with weights ``_HW_PHI``; the basis swings there ``_HB``, the B(4, 4) swing
  ``_H0, _H1, _H2``).
* Effort: the Gram matrix ``_GRAM`` of the ``b_j''``, ``J = c^T _GRAM c / (2 T^3)``.
* Dense grid of a plan (:meth:`RestToRestPlan.sample
  <ros_sphere_robot.core.planner.plan.RestToRestPlan.sample>`): 96 panels of 6 Gauss-Legendre
  nodes, the panel knots and the full phase nodes (``_GRID_X``), and the septic Hermite matrix
  ``_HERMITE`` of the interpolant on a panel.
"""

from __future__ import annotations

import math

import numpy as np
from numpy.typing import NDArray

from ros_sphere_robot.core.planner.swing import swing_basis

__all__: list[str] = []

FloatArray = NDArray[np.float64]

_N_QUAD = 96          # Gauss-Legendre nodes on [0, 1] for phi(T) (converged to ~1e-13)
_N_PANELS = 96        # panels of the dense grid used by RestToRestPlan.sample
_N_PANEL_QUAD = 6     # Gauss-Legendre nodes per panel


def _gauss(n: int) -> tuple[FloatArray, FloatArray]:
    """Return the ``n`` Gauss-Legendre nodes and weights on ``[0, 1]``."""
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

# Dense-grid nodes (normalised time): per-panel Gauss-Legendre nodes, the panel knots, and the
# full symmetric node set of phi(T); all evaluated by one vectorised fibre_jet call per plan.
_PX, _PW = _gauss(_N_PANEL_QUAD)
_GRID_X = np.concatenate([
    ((np.arange(_N_PANELS)[:, None] + _PX[None, :]) / _N_PANELS).ravel(),
    np.linspace(0.0, 1.0, _N_PANELS + 1), _QX])
_N_PQ = _N_PANELS * _N_PANEL_QUAD
