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

"""Plans of one swing: sampling against an independent ODE, rest outside, peaks."""

import dataclasses

import numpy as np
import pytest

from ros_sphere_robot.core import _planner_kernels as _kernels
from ros_sphere_robot.core.errors import InvalidInputError
from ros_sphere_robot.core.planner.geometric_phase import GeometricPhasePlanner
from ros_sphere_robot.core.planner.plan import _dense_grid
from ros_sphere_robot.core.planner.quadrature import _HERMITE, _N_PANELS, _PW, _PX, _QW, _QX
from ros_sphere_robot.core.planner.swing import _BASIS_R
from ros_sphere_robot.core.reduced import CartPole

from .common import HOOP, IDS, integrate_fibre as _integrate, SYSTEMS


@pytest.mark.parametrize('system', SYSTEMS, ids=IDS)
def test_sample_is_accurate_vectorised_and_at_rest_outside(system):
    planner = GeometricPhasePlanner(system)
    T = 1.3
    plan = planner.plan(-0.8 * planner.reach(T).phi_max, T)
    rng = np.random.default_rng(5)
    t = np.sort(rng.uniform(0.0, T, 60))
    phi, phi_dot = _integrate(plan, t)
    smp = plan.sample(t)
    scale = max(1.0, abs(plan.phi_des))
    np.testing.assert_allclose(smp.phi, phi, rtol=0, atol=1e-9 * scale,
                               err_msg='interpolated phi(t) against an independent ODE')
    np.testing.assert_allclose(smp.phi_dot, phi_dot, rtol=0, atol=1e-9 * scale / T)
    np.testing.assert_allclose(
        smp.phi_ddot, system.fibre_acceleration(smp.theta, smp.theta_dot, smp.theta_ddot),
        rtol=1e-14, atol=1e-12)
    grid = plan.sample(np.array([[0.2, 0.4], [0.6, 0.8]]))
    assert grid.phi.shape == (2, 2), 'sample keeps the shape of t'
    outside = plan.sample(np.array([-1.0, -1e-9, T + 1e-9, T + 5.0]))
    np.testing.assert_array_equal(outside.theta, 0.0)
    np.testing.assert_array_equal(outside.theta_dot, 0.0)
    np.testing.assert_array_equal(outside.theta_ddot, 0.0)
    np.testing.assert_array_equal(outside.phi_dot, 0.0)
    np.testing.assert_array_equal(outside.physical_input, 0.0)
    np.testing.assert_allclose(outside.phi, [0, 0, plan.phi_des, plan.phi_des], atol=1e-9)
    with pytest.raises(InvalidInputError):
        plan.sample(np.array([0.1, np.nan]))


def test_peaks_are_the_maxima_over_uniform_samples():
    plan = GeometricPhasePlanner(HOOP).plan(2.0, 1.0)
    smp = plan.sample(np.linspace(0.0, 1.0, 1025))
    peak_input, peak_speed = plan.peaks()
    assert peak_input == np.abs(smp.physical_input).max()
    assert peak_speed == HOOP.speed_scale * np.abs(smp.phi_dot).max()
    assert plan.peak_swing_rate() == np.abs(smp.theta_dot).max()
    assert plan.peak_swing == abs(plan.theta_m)
    theta = plan.sample(np.linspace(0.0, 1.0, 4001)).theta
    assert plan.peak_swing == pytest.approx(np.abs(theta).max(), rel=1e-6)
    with pytest.raises(dataclasses.FrozenInstanceError):
        plan.duration = 2.0


def test_base_is_the_analytic_swing_and_zero_outside():
    plan = GeometricPhasePlanner(CartPole()).plan(0.3, 1.2)
    t = np.array([-0.5, 0.0, 0.3, 0.6, 1.2, 2.0])
    theta, theta_dot, theta_ddot, inside = plan.base(t)
    np.testing.assert_array_equal(inside, [False, True, True, True, True, False])
    smp = plan.sample(t)
    np.testing.assert_array_equal(theta, smp.theta)
    np.testing.assert_array_equal(theta_dot, smp.theta_dot)
    np.testing.assert_array_equal(theta_ddot, smp.theta_ddot)
    assert theta[0] == theta[-1] == theta_ddot[-1] == 0.0


@pytest.mark.parametrize('system', SYSTEMS, ids=IDS)
def test_numpy_dense_grid_equals_the_compiled_one(system):
    """_dense_grid (the NumPy path) and _planner_kernels.dense_grid build the same interpolant."""
    kind, par = system._kernel_spec()
    T = 0.8
    m = 0.5 * GeometricPhasePlanner(system).amplitude_cap
    rc = np.ascontiguousarray(m * _BASIS_R[0, :2])
    phi_end, phi_dot_end, coeffs = _dense_grid(system, rc, T)
    k_end, k_dot_end, k_coeffs = _kernels.dense_grid(kind, par, rc, T, _N_PANELS, _PX, _PW, _QX,
                                                     _QW, _HERMITE)
    scale = max(1.0, abs(phi_end))
    assert phi_end == pytest.approx(k_end, rel=1e-12, abs=1e-14)
    assert abs(phi_dot_end - k_dot_end) <= 1e-12 * scale
    assert coeffs.shape == k_coeffs.shape == (_N_PANELS, 8)
    np.testing.assert_allclose(coeffs, k_coeffs, rtol=0, atol=1e-12 * scale)
    with pytest.raises(InvalidInputError):
        GeometricPhasePlanner(HOOP).plan(1.0, 1.0).sample([np.inf])
