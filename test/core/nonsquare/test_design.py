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

"""The weight-matrix rule: LQR gain, Hurwitz square loop, Lyapunov solutions."""

import numpy as np
import pytest

from ros_sphere_robot.core.errors import ParameterError
from ros_sphere_robot.core.nonsquare.design import design_weight_matrices, NonSquareParams
from ros_sphere_robot.core.nonsquare.systems import DoubleIntegrator, InvertedCartPole


def test_weight_matrices_make_the_square_loop_hurwitz_and_solve_lyapunov():
    cp = InvertedCartPole()
    A, B = cp.linearisation()
    params = NonSquareParams(aux_rate=2.0, lyapunov_weight=3.0)
    w = design_weight_matrices(A, B, params)
    np.testing.assert_allclose(w.M @ w.Lambda, w.K, atol=1e-12, err_msg='K = M Lambda')
    A_cl = A - B @ w.M @ w.Lambda
    assert np.all(np.linalg.eigvals(A_cl).real < 0), 'A - G M Lambda must be Hurwitz'
    np.testing.assert_allclose(A_cl.T @ w.P + w.P @ A_cl, -3.0 * np.eye(4), atol=1e-9,
                               err_msg='P solves A_cl^T P + P A_cl = -q_l I')
    assert np.all(np.linalg.eigvalsh(w.P) > 0), 'P must be positive definite'
    np.testing.assert_allclose(w.P_aux, 3.0 / 4.0 * np.eye(4), err_msg='P_a = q_l / (2 lambda)')


def test_weight_matrix_that_leaves_the_square_loop_unstable_is_rejected():
    """THESIS_NOTES Sec. 7: M = B^T for the double integrator gives A - G M poles {0, -1}."""
    A, B = DoubleIntegrator().linearisation()
    with pytest.raises(ParameterError, match='Hurwitz'):
        design_weight_matrices(A, B, NonSquareParams(), gain=B.T)
    w = design_weight_matrices(A, B, NonSquareParams(), gain=[[1.0, 2.0]])
    np.testing.assert_allclose(np.sort(w.poles.real), [-1.0, -1.0], atol=1e-6)
