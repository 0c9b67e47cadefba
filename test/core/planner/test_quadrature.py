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

"""The fixed nodes and matrices: half-node phase quadrature, effort Gram matrix, Hermite map."""

import numpy as np
import pytest

from ros_sphere_robot.core.planner.quadrature import (_GRAM, _GRID_X, _H0, _H1, _H2, _HB,
                                                      _HERMITE, _HW_PHI, _HX, _N_PANELS, _N_PQ,
                                                      _N_QUAD, _PW, _PX, _QX,
                                                      _S2_SQUARED_INTEGRAL)
from ros_sphere_robot.core.planner.swing import N_BASIS, swing_basis, swing_shape


def test_half_nodes_integrate_odd_integrands_of_the_phase():
    """Summing w (1 - 2x) F(x) over the lower half gives int_0^1 (1 - x) F dx for F odd."""
    assert _HX.size == _N_QUAD // 2 and np.all(_HX < 0.5)
    z = 1.0 - 2.0 * _HX
    # int_0^1 (1 - x) z^k dx = 1 / (2 (k + 2)) for odd k (the even part of 1 - x is 1/2)
    for k in (1, 3, 5, 11):
        assert _HW_PHI @ z**k == pytest.approx(1.0 / (2.0 * (k + 2)), rel=1e-13)
    # a non-polynomial odd integrand, against a dense independent quadrature
    x, w = np.polynomial.legendre.leggauss(400)
    x, w = 0.5 * (x + 1.0), 0.5 * w
    ref = w @ ((1.0 - x) * np.sin(3.0 * (1.0 - 2.0 * x)))
    assert _HW_PHI @ np.sin(3.0 * z) == pytest.approx(ref, rel=1e-13)


def test_basis_at_the_half_nodes_is_the_swing_basis():
    np.testing.assert_array_equal(_HB, swing_basis(_HX)[:, :3, :])
    assert _HB.shape == (N_BASIS, 3, _HX.size) and _HB.flags.c_contiguous
    s, s1, s2, _ = swing_shape(_HX)
    np.testing.assert_allclose(np.stack([_H0, _H1, _H2]), np.stack([s, s1, s2]), atol=1e-12)


def test_gram_matrix_is_the_effort_of_the_basis():
    """_GRAM = int_0^1 b_j'' b_k'' dx, symmetric positive definite; int s''^2 = 12500 / 7."""
    assert _S2_SQUARED_INTEGRAL == pytest.approx(12500.0 / 7.0, rel=1e-13)
    x, w = np.polynomial.legendre.leggauss(80)
    x, w = 0.5 * (x + 1.0), 0.5 * w
    b2 = swing_basis(x)[:, 2, :]
    np.testing.assert_allclose(_GRAM, (b2 * w) @ b2.T, rtol=1e-12, atol=1e-9)
    np.testing.assert_allclose(_GRAM, _GRAM.T, rtol=1e-14, atol=1e-9)
    assert np.all(np.linalg.eigvalsh(_GRAM) > 0.0)


def test_hermite_matrix_recovers_a_septic_polynomial():
    """Values and first three derivatives at s = 0 and 1 determine a degree-7 polynomial."""
    rng = np.random.default_rng(7)
    c = rng.normal(size=8)
    p = np.polynomial.Polynomial(c)
    y = [p.deriv(k)(0.0) if k else p(0.0) for k in range(4)]
    y += [p.deriv(k)(1.0) if k else p(1.0) for k in range(4)]
    np.testing.assert_allclose(_HERMITE @ np.array(y), c, rtol=1e-10, atol=1e-10)


def test_dense_grid_nodes_are_panels_then_knots_then_the_phase_nodes():
    assert _N_PQ == _N_PANELS * _PX.size and _PW.sum() == pytest.approx(1.0, rel=1e-14)
    assert _GRID_X.size == _N_PQ + _N_PANELS + 1 + _N_QUAD
    panels = _GRID_X[:_N_PQ].reshape(_N_PANELS, _PX.size)
    np.testing.assert_allclose(panels[3], (3.0 + _PX) / _N_PANELS, rtol=1e-15)
    np.testing.assert_array_equal(_GRID_X[_N_PQ:_N_PQ + _N_PANELS + 1],
                                  np.linspace(0.0, 1.0, _N_PANELS + 1))
    np.testing.assert_array_equal(_GRID_X[_N_PQ + _N_PANELS + 1:], _QX)
