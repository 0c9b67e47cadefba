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

"""The FAT non-square controller: adaptation signal, Lyapunov decrease, modes."""

import numpy as np
import pytest

from ros_sphere_robot.core.errors import InvalidInputError, ParameterError
from ros_sphere_robot.core.fat import FatParams
from ros_sphere_robot.core.nonsquare.controller import FatNonSquareController
from ros_sphere_robot.core.nonsquare.design import NonSquareParams
from ros_sphere_robot.core.nonsquare.nominal import PolarNominal
from ros_sphere_robot.core.nonsquare.simulation import simulate
from ros_sphere_robot.core.nonsquare.systems import DoubleIntegrator, Unicycle


def test_matched_adaptation_signal_is_lg_v():
    ctrl = FatNonSquareController.linear(DoubleIntegrator())
    x = np.array([0.3, -0.2])
    u, diag = ctrl.update(0.0, 0.01, x)
    P = ctrl.nominal.weights.P
    np.testing.assert_allclose(diag.adaptation_error, np.array([[0.0, 1.0]]) @ P @ x)
    np.testing.assert_allclose(u, -ctrl.nominal.weights.K @ x, err_msg='W_hat = 0 at t = 0')
    with pytest.raises(InvalidInputError):
        ctrl.update(0.0, 0.01, np.zeros(3))
    with pytest.raises(ParameterError):
        FatNonSquareController(Unicycle(), PolarNominal(), NonSquareParams(mode='auxiliary'))


def test_composite_lyapunov_function_decreases_for_a_disturbance_in_the_basis_span():
    """
    With d = W^T z(t) exactly (eps = 0), V_a = 1/2 x^T P x + 1/(2 gain) ||W - W_hat||^2 <= V_a(0).

    The per-step increase allowed is the O(dt^2) error of the zero-order-hold discretisation.
    """
    rng = np.random.default_rng(5)
    fat = FatParams(basis_order=2, window_s=10.0, gain=5.0, leakage=0.0, weight_bound=1e6)
    ctrl = FatNonSquareController.linear(DoubleIntegrator(),
                                         NonSquareParams(lyapunov_weight=10.0, fat=fat))
    w_true = rng.normal(size=(5, 1))
    basis, P, plant = ctrl.estimator.basis, ctrl.nominal.weights.P, DoubleIntegrator()

    def rhs(t, x, u):
        return plant.drift(x) + plant.input_matrix(x) @ (u + w_true.T @ basis(t))
    x, dt = np.array([1.0, -0.5]), 0.01
    v_a = []
    for i in range(3000):
        t = i * dt
        w_tilde = w_true - ctrl.estimator.weights
        v_a.append(0.5 * x @ P @ x + 0.5 / fat.gain * np.sum(w_tilde ** 2))
        u, _ = ctrl.update(t, dt, x)
        k1 = rhs(t, x, u)
        k2 = rhs(t + dt / 2, x + dt / 2 * k1, u)
        k3 = rhs(t + dt / 2, x + dt / 2 * k2, u)
        k4 = rhs(t + dt, x + dt * k3, u)
        x = x + dt / 6 * (k1 + 2 * k2 + 2 * k3 + k4)
    v_a = np.array(v_a)
    assert np.diff(v_a).max() < 1e-3 * v_a[0], 'V_a must not increase (up to ZOH error)'
    assert v_a[-1] < 0.05 * v_a[0], (
        f'V_a should fall by 20x in 30 s: {v_a[0]:.3f} -> {v_a[-1]:.3f}')


def test_thesis_literal_auxiliary_mode_stabilises_the_double_integrator():
    """Thesis-literal law u = M v, v = -Lambda x - W^T z, W_dot = G z x^T P_a, M = [1 2]."""
    fat = FatParams(basis_order=3, window_s=10.0, gain=5.0, weight_bound=100.0)
    params = NonSquareParams(mode='auxiliary', aux_rate=1.0, fat=fat)
    ctrl = FatNonSquareController.linear(DoubleIntegrator(), params, gain=[[1.0, 2.0]])
    run = simulate(DoubleIntegrator(), ctrl, [1.0, 0.0], 30.0, 0.01, None)
    assert np.linalg.norm(run.x[-1]) < 0.02, 'auxiliary mode converges for M = [1 2]'
    assert run.estimate.shape[1] == 2, 'the deviation estimate has the state dimension'
