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

"""Nominal laws: Aicardi's polar coordinates and law, its gradient, docking."""

import math

import numpy as np
import pytest

from ros_sphere_robot.core.nonsquare.nominal import polar_coordinates, PolarGains, PolarNominal
from ros_sphere_robot.core.nonsquare.systems import Unicycle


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
