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

"""Tests of core/controller.py: the backstepping law, its feedforward, limits and inputs."""

import dataclasses
import math

import numpy as np
import pytest

from ros_sphere_robot.core.controller import (backstepping_gains, ControllerParams,
                                              FatTrackingController, hoop_coefficients)
from ros_sphere_robot.core.dynamics import dynamics_blocks
from ros_sphere_robot.core.errors import InvalidInputError, ParameterError
from ros_sphere_robot.core.model import SphereParams, SphereState
from ros_sphere_robot.core.parameters import from_flat, iter_specs, to_flat
from ros_sphere_robot.tools.fat_scenarios import scenario_trajectory
from scipy.linalg import expm

DT = 0.005


def _chain(a, k_u):
    """Closed-loop matrix of the linear error chain x1' = x2, x2' = a x3, x3' = x4, x4' = u."""
    A = np.zeros((4, 4))
    A[0, 1] = 1.0
    A[1, 2] = a
    A[2, 3] = 1.0
    B = np.array([0.0, 0.0, 0.0, 1.0])
    return A, B, A + np.outer(B, k_u[:4])


@pytest.fixture(scope='module')
def trajectory():
    return scenario_trajectory()


def test_zero_dynamics_of_shell_acceleration_control_are_unstable():
    # Holding phi_ddot = v leaves theta_ddot ~ -m_p l g theta / (J_p - m_p R l): with
    # J_p < m_p R l this is +210 theta for the example robot, the reason the controller goes
    # through the pendulum lean instead of regulating the shell acceleration directly.
    hp = SphereParams().hoop()
    assert hp.J_p < hp.m_p * hp.R * hp.l
    growth = -hp.m_p * hp.l * hp.g / (hp.J_p - hp.m_p * hp.R * hp.l)
    assert growth == pytest.approx(210.2, abs=0.5), 'unstable zero dynamics ~ +210 theta'


def test_hoop_coefficients_match_the_notes():
    a, b = hoop_coefficients(SphereParams())
    assert a == pytest.approx(-22.93, abs=0.01)
    assert b == pytest.approx(0.109, abs=1e-3)


def test_backstepping_chain_is_stable_continuous_and_with_200_hz_hold():
    a, _ = hoop_coefficients(SphereParams())
    p = ControllerParams()
    k_u, _ = backstepping_gains(a, (p.position_gain, p.velocity_gain, p.lean_gain,
                                    p.lean_rate_gain))
    A, B, Acl = _chain(a, k_u)
    ev = np.linalg.eigvals(Acl)
    assert np.all(ev.real < -2.0), f'continuous closed-loop poles {ev}'
    m = np.zeros((5, 5))
    m[:4, :4] = A * DT
    m[:4, 4] = B * DT
    e = expm(m)
    rho = np.max(np.abs(np.linalg.eigvals(e[:4, :4] + np.outer(e[:4, 4], k_u[:4]))))
    assert rho < 0.99, f'discrete (200 Hz ZOH) spectral radius {rho}'


def test_backstepping_error_coordinates_obey_the_designed_dynamics():
    # In z = T x the closed loop must be -diag(c) + skew(1) (V = |z|^2/2 decreases).
    a, _ = hoop_coefficients(SphereParams())
    c = (1.5, 2.5, 3.5, 4.5)
    k_u, _ = backstepping_gains(a, c)
    _, _, Acl = _chain(a, k_u)
    A7 = np.zeros((7, 7))
    A7[0, 1], A7[1, 2], A7[1, 4], A7[2, 3], A7[4, 5], A7[5, 6] = 1.0, a, 1.0, 1.0, 1.0, 1.0
    eye = np.eye(7)
    z1 = eye[0]
    z2 = eye[1] + c[0] * eye[0]
    z3 = z2 @ A7 + z1 + c[1] * z2
    z4 = z3 @ A7 + z2 + c[2] * z3
    T = np.vstack([z1, z2, z3, z4])[:, :4]
    Az = T @ Acl @ np.linalg.inv(T)
    expected = -np.diag(c) + np.diag([1.0, 1.0, 1.0], 1) - np.diag([1.0, 1.0, 1.0], -1)
    np.testing.assert_allclose(Az, expected, atol=1e-9)


def test_disturbance_feedforward_cancels_a_known_disturbance():
    # x2' = a x3 + d: with d_hat = d (and its derivatives) the equilibrium has x1 = 0.
    a, _ = hoop_coefficients(SphereParams())
    k_u, _ = backstepping_gains(a, (2.0, 3.0, 4.0, 5.0))
    d = 1.7
    x3 = -d / a
    u = k_u @ np.array([0.0, 0.0, x3, 0.0, d, 0.0, 0.0])
    assert abs(u) < 1e-12, 'zero position error must be an equilibrium under a constant d'


def test_zero_error_reproduces_the_reference_feedforward(trajectory):
    # On the reference (plant = model), the torque is the reference's feedforward tau_ff:
    # the partial feedback linearisation through the 3-D model is exact.
    ctrl = FatTrackingController(ControllerParams(adaptive=False))
    for t in (0.3, 1.0, 1.7, 2.5, 3.4):
        ref = trajectory.sample(t)
        x = ref.state_array()
        tau, diag = ctrl.update(t, 0.0, x, ref)
        np.testing.assert_allclose(tau, ref.tau_ff, atol=2e-6,
                                   err_msg=f'torque differs from the feedforward at t = {t}')
        assert diag.position_error_norm == 0.0
        np.testing.assert_allclose(diag.lean_error, 0.0, atol=1e-12)
        assert not diag.saturated


def test_commanded_lean_acceleration_is_produced_by_the_model():
    # The torque makes the model's shell acceleration equal omega_dot = -H_oo^-1 (H_op qdd + h_o)
    # for the commanded q_ddot, i.e. rows 0:3 of H a + h = 0 hold with a = [omega_dot, qdd].
    params = SphereParams()
    ctrl = FatTrackingController(ControllerParams(adaptive=False, model=params))
    ref = scenario_trajectory().sample(0.0)
    x = SphereState(position=np.array([0.02, -0.01]), q=np.array([0.05, -0.03]),
                    omega=np.array([0.1, -0.2, 0.05]), q_dot=np.array([0.2, 0.1])).to_array()
    tau, diag = ctrl.update(0.0, 0.0, x, ref)
    H, h = dynamics_blocks(params, x)
    acc = np.linalg.solve(H, np.concatenate([np.zeros(3), tau]) - h)
    np.testing.assert_allclose(acc[3:], diag.q_ddot_command, rtol=1e-9, atol=1e-9)


def test_torque_limit_is_respected_and_reported(trajectory):
    ctrl = FatTrackingController(ControllerParams(adaptive=False, torque_limit=0.05))
    ref = trajectory.sample(0.0)
    x = SphereState.at_rest(x=0.5, y=-0.3).to_array()
    tau, diag = ctrl.update(0.0, DT, x, ref)
    assert np.all(np.abs(tau) <= 0.05 + 1e-15)
    assert diag.saturated
    assert np.max(np.abs(diag.torque_unsaturated)) > 0.05


def test_reset_clears_the_adaptive_state(trajectory):
    ctrl = FatTrackingController(ControllerParams())
    x = SphereState.at_rest(x=0.01).to_array()
    for k in range(50):
        t = k * DT
        x[6] += 0.01  # an unexplained angular velocity drift: the observer must learn it
        ctrl.update(t, DT, x, trajectory.sample(t))
    assert ctrl.weight_norm > 0.0
    ctrl.reset()
    assert ctrl.weight_norm == 0.0
    _, diag = ctrl.update(0.0, DT, x, trajectory.sample(0.0))
    np.testing.assert_allclose(diag.disturbance_estimate, 0.0)


def test_non_adaptive_variant_has_no_estimate(trajectory):
    ctrl = FatTrackingController(ControllerParams(adaptive=False))
    x = SphereState.at_rest(x=0.01).to_array()
    for k in range(20):
        x[6] += 0.01
        _, diag = ctrl.update(k * DT, DT, x, trajectory.sample(k * DT))
    assert ctrl.weight_norm == 0.0
    np.testing.assert_allclose(diag.disturbance_estimate, 0.0)


def test_parameters_are_documented_validated_and_flattenable():
    specs = {name: spec for name, _, _, spec in iter_specs(ControllerParams)}
    assert 'fat_gain' in specs and 'model.shell_mass' in specs
    assert all(spec.description for spec in specs.values())
    assert specs['torque_limit'].unit == 'N m'
    flat = to_flat(ControllerParams())
    flat['model.pendulum_mass'] = 1.8
    flat['fat_order'] = 4
    built = from_flat(ControllerParams, flat)
    assert built.model.pendulum_mass == 1.8 and built.fat_order == 4
    with pytest.raises(ParameterError, match='torque_limit'):
        ControllerParams(torque_limit=-1.0)
    with pytest.raises(ParameterError, match='fat_basis'):
        ControllerParams(fat_basis='chebyshev')
    with pytest.raises(ParameterError):
        FatTrackingController(dataclasses.replace(ControllerParams(), model=None))


def test_legendre_basis_also_runs(trajectory):
    ctrl = FatTrackingController(ControllerParams(fat_basis='legendre', fat_order=6))
    x = trajectory.sample(0.0).state_array()
    for k in range(10):
        tau, diag = ctrl.update(k * DT, DT, x, trajectory.sample(k * DT))
        assert np.all(np.isfinite(tau))


@pytest.mark.parametrize('bad', [
    {'state': np.zeros(12)},
    {'state': np.full(13, np.nan)},
    {'dt': -1.0},
    {'t': math.inf},
])
def test_bad_inputs_raise(trajectory, bad):
    ctrl = FatTrackingController()
    args = {'t': 0.0, 'dt': DT, 'state': trajectory.sample(0.0).state_array()}
    args.update(bad)
    with pytest.raises(InvalidInputError):
        ctrl.update(args['t'], args['dt'], args['state'], trajectory.sample(0.0))


def test_bad_reference_raises():
    ctrl = FatTrackingController()
    ref = scenario_trajectory().sample(0.0)
    bad = dataclasses.replace(ref, q=np.zeros(3))
    with pytest.raises(InvalidInputError, match='reference.q'):
        ctrl.update(0.0, DT, ref.state_array(), bad)
