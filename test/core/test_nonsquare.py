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

"""FAT control of non-square systems (thesis Ch. 4): design rule, models, closed loops."""

import math

import numpy as np
import pytest

from ros_sphere_robot.core.errors import InvalidInputError, ParameterError
from ros_sphere_robot.core.fat import FatParams
from ros_sphere_robot.core.nonsquare import (
    CartPole, design_weight_matrices, DoubleIntegrator, FatNonSquareController,
    NonSquareParams, polar_coordinates, PolarGains, PolarNominal, residual_error, scenarios,
    simulate, Unicycle)

SCENARIOS = scenarios()


def _initial_states(name, seed, count=3):
    """Seeded initial conditions inside each example's documented domain."""
    rng = np.random.default_rng(seed)
    out = []
    for _ in range(count):
        if name == 'double_integrator':
            out.append(rng.uniform(-2.0, 2.0, size=2))
        elif name == 'cart_pole':
            # domain of the LQR-balanced cart-pole used here: |p| <= 0.5 m, |theta| <= 0.3 rad,
            # |velocities| <= 0.3
            out.append(rng.uniform([-0.5, -0.3, -0.3, -0.3], [0.5, 0.3, 0.3, 0.3]))
        else:
            e, bearing = rng.uniform(0.5, 2.5), rng.uniform(-math.pi, math.pi)
            out.append(np.array([e * math.cos(bearing), e * math.sin(bearing),
                                 rng.uniform(-math.pi, math.pi)]))
    return out


def test_weight_matrices_make_the_square_loop_hurwitz_and_solve_lyapunov():
    cp = CartPole()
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


def test_cart_pole_linearisation_matches_finite_differences():
    cp = CartPole()
    A, B = cp.linearisation()
    h = 1e-6
    jac = np.column_stack([(cp.drift(h * e) - cp.drift(-h * e)) / (2 * h) for e in np.eye(4)])
    np.testing.assert_allclose(jac, A, atol=1e-6, err_msg='A = df/dx at the upright')
    np.testing.assert_allclose(cp.input_matrix(np.zeros(4)), B, atol=1e-12)
    # the upright is unstable: sqrt((M + m) g / (M l)) rad/s
    rate = math.sqrt(1.1 * 9.81 / 0.5)
    assert max(np.linalg.eigvals(A).real) == pytest.approx(rate, rel=1e-9)


def test_polar_coordinates_follow_aicardis_kinematics():
    """e_dot = -u cos(alpha), alpha_dot = u sin(alpha)/e - omega, theta_dot = u sin(alpha)/e."""
    un = Unicycle()
    x = np.array([-1.2, 0.7, 0.3])
    u, omega, h = 0.4, -0.25, 1e-6
    x_dot = un.input_matrix(x) @ np.array([u, omega])
    e, alpha, theta = polar_coordinates(x)
    e2, alpha2, theta2 = polar_coordinates(x + h * x_dot)
    np.testing.assert_allclose([(e2 - e) / h, (alpha2 - alpha) / h, (theta2 - theta) / h],
                               [-u * math.cos(alpha), u * math.sin(alpha) / e - omega,
                                u * math.sin(alpha) / e], rtol=1e-4)


def test_polar_gradient_matches_finite_differences_and_v_decreases():
    nom = PolarNominal(PolarGains(regularisation=0.0, adapt_outside_dock=True))
    x = np.array([-1.3, 0.7, 0.4])
    h = 1e-6
    fd = np.array([(nom.lyapunov(x + h * e) - nom.lyapunov(x - h * e)) / (2 * h)
                   for e in np.eye(3)])
    np.testing.assert_allclose(nom.gradient(x), fd, rtol=1e-6)
    v_dot = nom.gradient(x) @ Unicycle().input_matrix(x) @ nom.control(x)
    g = nom.gains
    e, alpha, _ = polar_coordinates(x)
    expected = -g.distance_weight * g.gamma * math.cos(alpha) ** 2 * e ** 2 - g.k * alpha ** 2
    assert v_dot == pytest.approx(expected, rel=1e-9), 'Aicardi: V_dot = -l g cos^2 e^2 - k a^2'


def test_docking_law_decreases_its_lyapunov_function():
    """Inside the dock: V = 1/2 (l e^2 + phi^2), V_dot = -l g p^2 - (k + g) phi^2."""
    nom = PolarNominal()
    g = nom.gains
    x = np.array([0.01, -0.015, 0.2])
    nom.update_mode(x)
    assert nom.docked, 'e = 1.8 cm is inside the 3 cm dock radius'
    v_dot = nom.gradient(x) @ Unicycle().input_matrix(x) @ nom.control(x)
    p = x[0] * math.cos(x[2]) + x[1] * math.sin(x[2])
    expected = -g.distance_weight * g.gamma * p ** 2 - (g.k + g.gamma) * x[2] ** 2
    assert v_dot == pytest.approx(expected, rel=1e-12)
    nom.update_mode(np.array([0.08, 0.0, 0.0]))
    assert nom.docked, 'hysteresis: stays docked below the 10 cm undock radius'
    nom.update_mode(np.array([0.12, 0.0, 0.0]))
    assert not nom.docked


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


# Final-state thresholds (Euclidean norm of the state at t = 30 s; the unicycle's heading is
# wrapped). Clean: no disturbance; disturbed: with the scenario's unknown d(t), adaptive.
CLEAN = {'double_integrator': 0.01, 'cart_pole': 0.01, 'unicycle': 0.03}
DISTURBED = {'double_integrator': 0.05, 'cart_pole': 0.05, 'unicycle': 0.03}
# Minimum ratio residual(non-adaptive) / residual(adaptive) over the last 10 s, disturbed.
RATIO = {'double_integrator': 10.0, 'cart_pole': 10.0, 'unicycle': 4.0}


@pytest.mark.parametrize('name', list(SCENARIOS), ids=list(SCENARIOS))
def test_each_case_converges_and_adaptation_beats_the_nominal_law(name):
    sc = SCENARIOS[name]
    bound = sc.controller(True).estimator.params.weight_bound
    for seed, x0 in enumerate(_initial_states(name, seed=10 + len(name))):
        clean = sc.run(x0, adaptive=True, disturbed=False)
        assert np.linalg.norm(clean.x[-1]) < CLEAN[name], (
            f'{name} from {np.round(x0, 3)}: adaptive, no disturbance, final |x| = '
            f'{np.linalg.norm(clean.x[-1]):.4f} should be below {CLEAN[name]}')
        adaptive = sc.run(x0, adaptive=True, disturbed=True)
        nominal = sc.run(x0, adaptive=False, disturbed=True)
        assert np.linalg.norm(adaptive.x[-1]) < DISTURBED[name], (
            f'{name} from {np.round(x0, 3)}: adaptive with d(t), final |x| = '
            f'{np.linalg.norm(adaptive.x[-1]):.4f} should be below {DISTURBED[name]}')
        r_ad, r_nom = residual_error(adaptive, 10.0), residual_error(nominal, 10.0)
        assert r_nom > RATIO[name] * r_ad, (
            f'{name} from {np.round(x0, 3)}: FAT should cut the residual error at least '
            f'{RATIO[name]}x: {r_ad:.4f} adaptive vs {r_nom:.4f} non-adaptive')
        for run in (clean, adaptive):
            assert run.weight_norm.max() < 0.5 * bound, (
                f'{name}: weights stay well inside the projection bound '
                f'({run.weight_norm.max():.2f} vs {bound})')


def test_thesis_literal_auxiliary_mode_stabilises_the_double_integrator():
    """Thesis-literal law u = M v, v = -Lambda x - W^T z, W_dot = G z x^T P_a, M = [1 2]."""
    sc = SCENARIOS['double_integrator']
    fat = FatParams(basis_order=3, window_s=10.0, gain=5.0, weight_bound=100.0)
    params = NonSquareParams(mode='auxiliary', aux_rate=1.0, fat=fat)
    ctrl = FatNonSquareController.linear(DoubleIntegrator(), params, gain=[[1.0, 2.0]])
    run = simulate(sc.system, ctrl, [1.0, 0.0], 30.0, 0.01, None)
    assert np.linalg.norm(run.x[-1]) < 0.02, 'auxiliary mode converges for M = [1 2]'
    assert run.estimate.shape[1] == 2, 'the deviation estimate has the state dimension'


def test_demo_accepts_help(capsys):
    from ros_sphere_robot.tools.nonsquare_demo import main
    with pytest.raises(SystemExit) as exc:
        main(['--help'])
    assert exc.value.code == 0
    assert '--out' in capsys.readouterr().out
