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

"""The non-square plants: linearisations, input matrices, dimensions."""

import math

import numpy as np
import pytest

from ros_sphere_robot.core.errors import ParameterError
from ros_sphere_robot.core.nonsquare.systems import DoubleIntegrator, InvertedCartPole, Unicycle


def test_cart_pole_linearisation_matches_finite_differences():
    cp = InvertedCartPole()
    A, B = cp.linearisation()
    h = 1e-6
    jac = np.column_stack([(cp.drift(h * e) - cp.drift(-h * e)) / (2 * h) for e in np.eye(4)])
    np.testing.assert_allclose(jac, A, atol=1e-6, err_msg='A = df/dx at the upright')
    np.testing.assert_allclose(cp.input_matrix(np.zeros(4)), B, atol=1e-12)
    # the upright is unstable: sqrt((M + m) g / (M l)) rad/s
    rate = math.sqrt(1.1 * 9.81 / 0.5)
    assert max(np.linalg.eigvals(A).real) == pytest.approx(rate, rel=1e-9)


def test_double_integrator_and_unicycle_models():
    di = DoubleIntegrator()
    A, B = di.linearisation()
    x = np.array([0.7, -0.4])
    np.testing.assert_array_equal(di.drift(x), A @ x, err_msg='linear: f(x) = A x')
    np.testing.assert_array_equal(di.input_matrix(x), B)
    assert (di.n_states, di.n_inputs) == (2, 1)
    un = Unicycle()
    assert (un.n_states, un.n_inputs) == (3, 2) and un.angle_indices == (2,)
    x = np.array([1.0, -2.0, 0.6])
    np.testing.assert_array_equal(un.drift(x), np.zeros(3))
    np.testing.assert_allclose(un.input_matrix(x) @ [2.0, 0.5],
                               [2.0 * math.cos(0.6), 2.0 * math.sin(0.6), 0.5], rtol=1e-15)
    cp = InvertedCartPole()
    assert (cp.n_states, cp.n_inputs) == (4, 1)
    np.testing.assert_array_equal(cp.drift(np.zeros(4)), np.zeros(4))  # upright at rest
    with pytest.raises(ParameterError, match='pole_length'):
        InvertedCartPole(pole_length=-1.0)
