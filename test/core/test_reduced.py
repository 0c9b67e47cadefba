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

"""Reduced base/fibre systems: parameter map, PFL consistency, parity, energy, 3-D reduction."""

import math

import numpy as np
import pytest

from ros_sphere_robot.core.errors import InvalidInputError, ParameterError
from ros_sphere_robot.core.model import OMEGA, POS, Q, QDOT, SphereParams, SphereState
from ros_sphere_robot.core.planner import GeometricPhasePlanner
from ros_sphere_robot.core.reduced import CartPole, HoopPendulum, PlanarBallbot
from ros_sphere_robot.core.simulation import simulate
from scipy.integrate import solve_ivp

SYSTEMS = [HoopPendulum.from_sphere(SphereParams()), CartPole(), PlanarBallbot()]
IDS = [s.name for s in SYSTEMS]


def _random_points(system, rng, n=200):
    lim = min(system.base_limit * 0.9, 3.0)
    theta = rng.uniform(-lim, lim, n)
    theta_dot = rng.uniform(-8.0, 8.0, n)
    u = rng.uniform(-60.0, 60.0, n)
    return theta, theta_dot, u


def test_example_robot_linearisation():
    hoop = HoopPendulum.from_sphere(SphereParams())
    assert hoop.J_c == pytest.approx(0.031667, abs=1e-6), 'J_c = (2/3) m R^2 + (m + m_p) R^2'
    assert hoop.J_p == pytest.approx(0.0032, abs=1e-12), 'J_p = J_t + m_p l_c^2 (beam)'
    assert hoop.a == pytest.approx(-22.93, abs=5e-3), 'a = -m_p g l / (J_c - m_p R l)'
    assert hoop.b == pytest.approx(0.109, abs=5e-4), 'b = -(J_p - m_p R l) / (J_c - m_p R l)'


@pytest.mark.parametrize('system', SYSTEMS, ids=IDS)
def test_linearisation_matches_derivatives_at_rest(system):
    eps = 1e-6
    a_fd = (system.fibre_acceleration(eps, 0.0, 0.0)
            - system.fibre_acceleration(-eps, 0.0, 0.0)) / (2 * eps)
    b_fd = (system.fibre_acceleration(0.0, 0.0, eps)
            - system.fibre_acceleration(0.0, 0.0, -eps)) / (2 * eps)
    assert a_fd == pytest.approx(system.a, rel=1e-8), 'a is dF/dtheta at rest'
    assert b_fd == pytest.approx(system.b, rel=1e-8), 'b is dF/du at rest'


def test_signs_of_the_linearisations():
    hoop, cart, bot = SYSTEMS
    assert hoop.a < 0 and cart.a < 0, 'hanging pendulum / pole: restoring (a < 0)'
    assert bot.a > 0, 'ballbot body above the ball: unstable (a > 0)'
    assert cart.a == pytest.approx(-cart.gravity), 'cart-pole a = -g'
    assert cart.b == pytest.approx(-cart.pole_inertia / (cart.pole_mass * cart.pole_com))


@pytest.mark.parametrize('system', SYSTEMS, ids=IDS)
def test_parity_conditions(system):
    """F odd in (theta, u), even in theta_dot: why phi_dot(T) = 0 for every swing."""
    rng = np.random.default_rng(1)
    th, thd, u = _random_points(system, rng)
    F = system.fibre_acceleration(th, thd, u)
    scale = np.max(np.abs(F))
    np.testing.assert_allclose(system.fibre_acceleration(-th, thd, -u), -F, rtol=0,
                               atol=1e-13 * scale, err_msg='F must be odd in (theta, u)')
    np.testing.assert_allclose(system.fibre_acceleration(th, -thd, u), F, rtol=0,
                               atol=1e-13 * scale, err_msg='F must be even in theta_dot')


@pytest.mark.parametrize('system', SYSTEMS, ids=IDS)
def test_pfl_inverse_is_consistent_with_full_dynamics(system):
    """Driving the full dynamics with the PFL input gives theta_ddot = u, phi_ddot = F."""
    rng = np.random.default_rng(2)
    th, thd, u = _random_points(system, rng)
    phi = rng.uniform(-5, 5, th.size)
    phid = rng.uniform(-5, 5, th.size)
    state = np.array([th, phi, thd, phid])
    d = system.full_dynamics(state, system.physical_input(th, thd, u))
    np.testing.assert_allclose(d[0], thd, atol=0, err_msg='d theta / dt = theta_dot')
    np.testing.assert_allclose(d[1], phid, atol=0, err_msg='d phi / dt = phi_dot')
    np.testing.assert_allclose(d[2], u, rtol=1e-11, atol=1e-10,
                               err_msg='collocated PFL: theta_ddot = u')
    np.testing.assert_allclose(d[3], system.fibre_acceleration(th, thd, u), rtol=1e-11,
                               atol=1e-10, err_msg='fibre: phi_ddot = F(theta, theta_dot, u)')
    # Independent of phi and phi_dot (base-free fibre).
    d2 = system.full_dynamics(np.array([th, 0 * phi, thd, 0 * phid]),
                              system.physical_input(th, thd, u))
    np.testing.assert_allclose(d2[2:], d[2:], rtol=1e-13, atol=1e-12)


@pytest.mark.parametrize('system', SYSTEMS, ids=IDS)
def test_fibre_jet_matches_finite_differences(system):
    rng = np.random.default_rng(3)
    th, thd, u = _random_points(system, rng, 50)
    F, F_th, F_thd, F_u = system.fibre_jet(th, thd, u)
    e = 1e-6
    fa = system.fibre_acceleration
    np.testing.assert_allclose(F, fa(th, thd, u), rtol=1e-13, atol=1e-12)
    for analytic, plus, minus, name in (
            (F_th, fa(th + e, thd, u), fa(th - e, thd, u), 'F_theta'),
            (F_thd, fa(th, thd + e, u), fa(th, thd - e, u), 'F_theta_dot'),
            (F_u, fa(th, thd, u + e), fa(th, thd, u - e), 'F_u')):
        fd = (plus - minus) / (2 * e)
        np.testing.assert_allclose(analytic, fd, rtol=1e-6, atol=1e-6 * np.max(np.abs(fd)),
                                   err_msg=name)


@pytest.mark.parametrize('system', SYSTEMS, ids=IDS)
def test_energy_balance_of_the_full_dynamics(system):
    """dE/dt equals the input power: E(t) - E(0) = int P dt (free motion: E conserved)."""
    amp = {'N m': 0.05, 'N': 0.5}[system.input_unit]
    lim = 0.02 if system.a > 0 else 0.5  # the ballbot falls: start it near upright

    def tau(t):
        return amp * math.sin(7.0 * t) + 0.3 * amp * math.cos(3.0 * t)

    def rhs(t, y):
        x = y[:4]
        p = float(system.input_power(x, tau(t)))
        return np.concatenate([system.full_dynamics(x, tau(t)), [p]])

    x0 = np.array([lim, 0.0, 0.0, 0.0, 0.0])
    t_end = 0.5 if system.a > 0 else 2.0
    sol = solve_ivp(rhs, (0.0, t_end), x0, method='DOP853', rtol=1e-12, atol=1e-12)
    assert sol.success
    energy = system.energy(sol.y[:4])
    drift = energy - energy[0] - sol.y[4]
    scale = max(1.0, float(np.max(np.abs(energy - energy[0]))))
    assert np.max(np.abs(drift)) < 1e-9 * scale, (
        f'{system.name}: energy balance violated by {np.max(np.abs(drift)):.2e} J')
    assert np.max(np.abs(sol.y[0])) < system.base_limit, 'stayed in the admissible range'


def test_parameter_validation():
    with pytest.raises(ParameterError, match='must exceed'):
        HoopPendulum(J_c=0.001, J_p=0.0032, m_p=1.5, l=0.04, R=0.1)
    with pytest.raises(ParameterError, match='m_p'):
        HoopPendulum(m_p=-1.0)
    with pytest.raises(ParameterError, match='pole_inertia'):
        CartPole(pole_inertia=0.001)
    with pytest.raises(InvalidInputError, match='shape'):
        SYSTEMS[0].full_dynamics(np.zeros(3), 0.0)


@pytest.mark.parametrize('heading', [0.0, 0.7, -2.4])
def test_straight_rolling_of_the_3d_model_is_the_hoop_pendulum(heading):
    """
    Straight rolling along the shell's x axis: 3-D model == hoop-pendulum, tau1 = tau_theta.

    The shell starts at rest rotated by ``heading`` about z (so its x axis points along the
    heading); the torque is the hoop's PFL torque of a geometric-phase swing, applied open loop
    to both models with tight DOP853 integration. Then R phi is the travel along the heading,
    q1 = theta - phi, and nothing leaves the vertical plane of travel.
    """
    params = SphereParams()
    hoop = HoopPendulum.from_sphere(params)
    plan = GeometricPhasePlanner(hoop).plan(1.5, 1.0)

    def tau_theta(t):
        th, thd, thdd, _ = plan.base(t)
        return float(hoop.physical_input(th, thd, thdd))

    T = 1.2  # includes 0.2 s of rest after the swing
    quat = (0.0, 0.0, math.sin(heading / 2), math.cos(heading / 2))
    x0 = SphereState.at_rest(0.3, -0.2, quaternion=quat)
    times, xs = simulate(params, x0, lambda t, x: (tau_theta(t), 0.0), T, 0.05,
                         method='DOP853', zoh=False, rtol=1e-12, atol=1e-12)
    sol = solve_ivp(lambda t, x: hoop.full_dynamics(x, tau_theta(t)), (0.0, T),
                    np.zeros(4), method='DOP853', t_eval=times, rtol=1e-12, atol=1e-12)
    assert sol.success
    theta, phi, theta_dot, phi_dot = sol.y
    direction = np.array([math.cos(heading), math.sin(heading)])
    normal = np.array([-math.sin(heading), math.cos(heading)])
    disp = xs[:, POS] - np.array([0.3, -0.2])
    np.testing.assert_allclose(disp @ direction, params.shell_radius * phi, rtol=0, atol=1e-9,
                               err_msg='travel = R phi along the heading')
    np.testing.assert_allclose(disp @ normal, 0.0, atol=1e-9, err_msg='no lateral drift')
    np.testing.assert_allclose(xs[:, Q][:, 0], theta - phi, atol=1e-9, err_msg='q1 = theta-phi')
    np.testing.assert_allclose(xs[:, Q][:, 1], 0.0, atol=1e-9, err_msg='q2 stays 0')
    np.testing.assert_allclose(xs[:, QDOT][:, 0], theta_dot - phi_dot, atol=1e-9)
    omega = xs[:, OMEGA]
    np.testing.assert_allclose(omega[:, :2] @ normal, phi_dot, atol=1e-9,
                               err_msg='omega = phi_dot about the axis normal to the plane')
    np.testing.assert_allclose(omega[:, 2], 0.0, atol=1e-9, err_msg='no spin')
    # And the swing ends where the planner said, at rest.
    assert params.shell_radius * phi[-1] == pytest.approx(0.15, abs=1e-9)
    assert abs(phi_dot[-1]) < 1e-9
