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

"""Each perturbation acts as documented in core/perturbations.py."""

import math

import numpy as np
import pytest
from ros_sphere_robot.core import dynamics as dyn
from ros_sphere_robot.core.errors import ParameterError
from ros_sphere_robot.core.kinematics import (gimbal_axes, quat_conjugate, quat_from_rotvec,
                                              quat_multiply, quat_to_rotvec)
from ros_sphere_robot.core.model import SphereParams, SphereState
from ros_sphere_robot.core.parameters import from_flat, iter_specs, to_flat
from ros_sphere_robot.core.perturbations import (DisturbanceTorque, gravity_vector,
                                                 MeasurementNoise, Perturbations)
from ros_sphere_robot.core.simulation import simulate, SpherePlant

P = SphereParams(pendulum_inertia_axial=4e-4)


def moving_state(seed):
    rng = np.random.default_rng(seed)
    x = SphereState.at_rest(quaternion=(0.1, -0.2, 0.05, 1.0)).to_array()
    x[6:9] = rng.normal(size=3)
    x[9:11] += rng.uniform(-0.3, 0.3, 2)
    x[11:13] = rng.normal(size=2)
    return x


def energy_rate(p, x, pert, tau, t=0.0):
    """dE/dt along the perturbed x_dot, by a central difference of the energy."""
    xd = dyn.state_derivative(x, tau, p, pert, t)
    g = pert.gravity(p.gravity)
    eps = 1e-6
    return (dyn.energy(p, x + eps * xd, g) - dyn.energy(p, x - eps * xd, g)) / (2 * eps)


def test_rolling_resistance_and_spin_friction_remove_energy_at_the_predicted_rate():
    pert = Perturbations(rolling_resistance=0.02, spin_friction=0.01)
    for seed in range(5):
        x = moving_state(seed)
        w = x[6:9]
        predicted = -0.02 * (w[0] ** 2 + w[1] ** 2) - 0.01 * w[2] ** 2
        assert energy_rate(P, x, pert, np.zeros(2)) == pytest.approx(predicted, rel=1e-7), (
            'viscous dissipation must remove c_r |omega_h|^2 + c_s omega_z^2')
    # integrated over a trajectory: E(T) - E(0) = -integral of the dissipated power
    x0 = moving_state(7)
    t, xs = simulate(P, x0, None, 2.0, 1e-3, method='DOP853', perturbations=pert)
    loss = 0.02 * (xs[:, 6] ** 2 + xs[:, 7] ** 2) + 0.01 * xs[:, 8] ** 2
    h = t[1] - t[0]
    integral = h / 3 * (loss[0] + loss[-1] + 4 * loss[1:-1:2].sum() + 2 * loss[2:-1:2].sum())
    lost = dyn.energy(P, xs[0]) - dyn.energy(P, xs[-1])
    assert lost > 0.0
    assert lost == pytest.approx(integral, rel=1e-8)


def test_spin_friction_decays_a_pure_spin_exponentially():
    # Spinning about the vertical with the pendulum hanging is a relative equilibrium; only the
    # shell and the pendulum's axial inertia spin: omega_z = w0 exp(-c_s t / (J_o + J_a)).
    c_s = 0.003
    x0 = SphereState.at_rest().to_array()
    x0[8] = 2.0
    t, xs = simulate(P, x0, None, 1.0, 0.01, method='DOP853',
                     perturbations=Perturbations(spin_friction=c_s))
    inertia = P.shell_inertia + P.pendulum_inertia_axial
    assert np.allclose(xs[:, 8], 2.0 * np.exp(-c_s * t / inertia), rtol=1e-9, atol=0)
    assert np.abs(xs[:, 9:13]).max() < 1e-12, 'the hanging pendulum stays hanging'
    assert np.abs(xs[:, 0:2]).max() < 1e-12, 'pure spin does not translate the robot'


@pytest.mark.parametrize('direction', [0.0, 0.7, -2.0])
@pytest.mark.parametrize('theta', [0.0, 0.1])
def test_slope_accelerates_a_resting_robot_downhill_as_predicted(direction, theta):
    # Planar prediction (Lagrange, x along the downhill direction t, theta the pendulum angle
    # from the floor normal towards t):
    # [m + m_p + J_o/R^2, m_p l c; m_p l c, J_t + m_p l^2] [x'', theta''] =
    #     [(m + m_p) g sin(alpha), m_p l g sin(alpha - theta)],  c = cos(theta).
    alpha = 0.1
    p = P
    m, mp, lc, R, g = p.shell_mass, p.pendulum_mass, p.pendulum_com, p.shell_radius, p.gravity
    mass = np.array([[m + mp + p.shell_inertia / R ** 2, mp * lc * math.cos(theta)],
                     [mp * lc * math.cos(theta), p.pendulum_inertia_transverse + mp * lc ** 2]])
    force = np.array([(m + mp) * g * math.sin(alpha), mp * lc * g * math.sin(alpha - theta)])
    x_dd, theta_dd = np.linalg.solve(mass, force)
    assert x_dd > 0.0
    quat = quat_from_rotvec([0.0, 0.0, direction])
    x = SphereState(quaternion=quat, q=np.array([-theta, 0.0])).to_array()
    pert = Perturbations(slope=alpha, slope_direction=direction)
    xd = dyn.state_derivative(x, np.zeros(2), p, pert)
    t_dir = np.array([math.cos(direction), math.sin(direction)])
    centre_acc = p.shell_radius * np.array([xd[7], -xd[6]])
    assert centre_acc == pytest.approx(x_dd * t_dir, abs=1e-12), 'downhill acceleration'
    axis = np.cross(np.append(t_dir, 0.0), [0.0, 0.0, 1.0])
    omega_p_dot = xd[6:9] + gimbal_axes(x[2:6], x[9]) @ xd[11:13]
    assert omega_p_dot @ axis == pytest.approx(theta_dd, abs=1e-10)
    # and the robot then rolls downhill
    _, xs = simulate(p, x, None, 0.5, 0.01, perturbations=pert)
    travel = (xs[-1, 0:2] - xs[0, 0:2]) @ t_dir
    assert travel > 0.5 * 0.5 * x_dd * 0.25 ** 2


def test_gravity_vector():
    g = gravity_vector(9.81, 0.2, 0.5)
    assert np.linalg.norm(g) == pytest.approx(9.81)
    assert g[2] == pytest.approx(-9.81 * math.cos(0.2))
    assert math.atan2(g[1], g[0]) == pytest.approx(0.5)
    assert np.array_equal(Perturbations().gravity(9.81), [0.0, 0.0, -9.81])


def test_disturbance_torque_enters_the_moment_balance_as_documented():
    dist = DisturbanceTorque(bias=(0.01, -0.02, 0.005), amplitude=(0.03, 0.0, -0.01),
                             frequency=2.0, phase=0.4)
    pert = Perturbations(disturbance=dist)
    rng = np.random.default_rng(3)
    for t in (0.0, 0.13, 0.77):
        expected = np.array(dist.bias) + np.array(dist.amplitude) * math.sin(
            2 * math.pi * 2.0 * t + 0.4)
        assert np.allclose(dist.torque(t), expected)
        x = moving_state(int(rng.integers(100)))
        tau = rng.normal(size=2) * 0.1
        xd = dyn.state_derivative(x, tau, P, pert, t)
        acc = dyn.accelerations(P, x, tau, tau_ext=expected)
        assert np.allclose(xd[6:9], acc[:3], atol=1e-14)
        assert np.allclose(xd[11:13], acc[3:], atol=1e-14)
        H, h = dyn.dynamics_blocks(P, x)
        a = np.concatenate([xd[6:9], xd[11:13]])
        assert np.allclose(H @ a + h, np.concatenate([expected, tau]), atol=1e-12)
        assert energy_rate(P, x, pert, tau, t) == pytest.approx(
            dyn.power(x, tau, expected), rel=1e-7)
    # a vertical torque on a robot at hanging rest spins it up at tau_z / (J_o + J_a)
    pert = Perturbations(disturbance=DisturbanceTorque(bias=(0.0, 0.0, 0.002)))
    xd = dyn.state_derivative(SphereState.at_rest().to_array(), np.zeros(2), P, pert)
    assert xd[8] == pytest.approx(0.002 / (P.shell_inertia + P.pendulum_inertia_axial))


def test_measurement_noise_has_the_configured_std_and_is_seeded():
    noise = MeasurementNoise(position=0.01, orientation=0.02, omega=0.05, q=0.003, q_dot=0.04)
    plant = SpherePlant(P, Perturbations(noise=noise), seed=42)
    x = moving_state(1)
    plant.reset(x)
    ys = np.array([plant.measure() for _ in range(20000)])
    assert np.array_equal(plant.state, x), 'measuring must not change the true state'
    err = ys - x

    def check(cols, std, name):
        measured = err[:, cols].std(axis=0)
        assert np.allclose(measured, std, rtol=0.03), f'{name} noise std {measured} != {std}'
        assert np.abs(err[:, cols].mean(axis=0)).max() < 4 * std / math.sqrt(len(ys))

    check(slice(0, 2), 0.01, 'position')
    check(slice(6, 9), 0.05, 'omega')
    check(slice(9, 11), 0.003, 'q')
    check(slice(11, 13), 0.04, 'q_dot')
    assert np.allclose(np.linalg.norm(ys[:, 2:6], axis=1), 1.0, atol=1e-14)
    qinv = quat_conjugate(x[2:6])
    rot = np.array([quat_to_rotvec(quat_multiply(y, qinv)) for y in ys[:2000, 2:6]])
    assert np.allclose(rot.std(axis=0), 0.02, rtol=0.1), 'orientation noise (rotation vector)'
    # seeded: the same seed replays the same noise, reset replays it, another seed differs
    other = SpherePlant(P, Perturbations(noise=noise), seed=42)
    other.reset(x)
    assert np.array_equal(other.measure(), ys[0])
    plant.reset(x)
    assert np.array_equal(plant.measure(), ys[0])
    third = SpherePlant(P, Perturbations(noise=noise), seed=43)
    third.reset(x)
    assert not np.array_equal(third.measure(), ys[0])


def test_parameters_are_validated_and_exposed():
    with pytest.raises(ParameterError, match='rolling_resistance'):
        Perturbations(rolling_resistance=-1.0)
    with pytest.raises(ParameterError, match='slope'):
        Perturbations(slope=2.0)
    with pytest.raises(ParameterError, match='amplitude'):
        DisturbanceTorque(amplitude=(0.0, 0.0))
    with pytest.raises(ParameterError, match='position'):
        MeasurementNoise(position=-0.1)
    names = [name for name, _, _, _ in iter_specs(Perturbations)]
    assert 'disturbance.bias' in names and 'noise.q_dot' in names and 'slope' in names
    for _, _, _, spec in iter_specs(Perturbations):
        assert spec.unit and spec.description
    pert = Perturbations(spin_friction=0.1, noise=MeasurementNoise(q=0.01))
    assert from_flat(Perturbations, to_flat(pert)) == pert
    assert pert.as_array().shape == (dyn.N_PERTURBATION,)


def test_energy_with_tilted_gravity_is_conserved_on_a_slope():
    # the slope only tilts gravity: with no dissipation the energy in the tilted field is
    # conserved while the robot rolls downhill and gains speed
    pert = Perturbations(slope=0.15, slope_direction=1.0)
    x0 = moving_state(3)
    _, xs = simulate(P, x0, None, 2.0, 0.01, method='DOP853', perturbations=pert)
    g = pert.gravity(P.gravity)
    e = np.array([dyn.energy(P, x, g) for x in xs])
    assert np.abs(e - e[0]).max() < 1e-10 * (1.0 + abs(e[0]))
    kinetic_start = dyn.energy(P, x0, np.zeros(3))  # zero gravity: kinetic energy only
    kinetic_end = dyn.energy(P, xs[-1], np.zeros(3))
    assert kinetic_end > kinetic_start, 'the robot must gain kinetic energy going downhill'
    downhill = np.array([math.cos(1.0), math.sin(1.0)])
    assert (xs[-1, 0:2] - xs[0, 0:2]) @ downhill > 0.1
