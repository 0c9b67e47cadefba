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

"""Tests of the parameter and state value objects (core/model.py)."""

import math

import numpy as np
import pytest
from ros_sphere_robot.core.errors import InvalidInputError, ParameterError
from ros_sphere_robot.core.kinematics import pendulum_axis
from ros_sphere_robot.core.model import (OMEGA, POS, Q, QDOT, QUAT, SphereParams, SphereState,
                                         STATE_SIZE)
from ros_sphere_robot.core.parameters import iter_specs


def test_defaults_are_the_example_robot_of_the_notes():
    p = SphereParams()
    assert p == SphereParams.uniform_beam()
    hoop = p.hoop()
    # THESIS_NOTES Sec. 2: J_c = 0.031667, J_p = 0.0032 for the example robot
    assert hoop.J_c == pytest.approx(0.0316667, rel=1e-5)
    assert hoop.J_p == pytest.approx(0.0032, rel=1e-12)
    assert hoop.J_p == pytest.approx(4.0 / 3.0 * p.pendulum_mass * p.pendulum_com ** 2)
    assert p.shell_inertia == pytest.approx(2.0 / 3.0 * 0.1 ** 2)
    for _, _, _, spec in iter_specs(SphereParams):
        assert spec.unit and spec.description


def test_constructors_and_scaling():
    beam = SphereParams.uniform_beam(beam_length=0.06, pendulum_mass=2.0)
    assert beam.pendulum_com == pytest.approx(0.03)
    assert beam.pendulum_inertia_transverse == pytest.approx(2.0 * 0.06 ** 2 / 12)
    point = SphereParams.point_mass(pendulum_com=0.05)
    assert point.pendulum_inertia_transverse == 0.0 and point.pendulum_inertia_axial == 0.0
    scaled = beam.scaled(mass_factor=1.2, inertia_factor=0.8)
    assert scaled.shell_mass == pytest.approx(1.2 * beam.shell_mass)
    assert scaled.pendulum_inertia_transverse == pytest.approx(
        0.8 * beam.pendulum_inertia_transverse)
    assert scaled.shell_radius == beam.shell_radius


def test_parameter_validation():
    with pytest.raises(ParameterError, match='pendulum_com'):
        SphereParams(pendulum_com=0.1)
    with pytest.raises(ParameterError, match='shell_mass'):
        SphereParams(shell_mass=-1.0)
    with pytest.raises(ParameterError, match='pendulum_inertia_transverse'):
        SphereParams(pendulum_inertia_transverse=-1e-3)
    with pytest.raises(ParameterError, match='axial'):
        SphereParams(pendulum_inertia_axial=1.0)
    with pytest.raises(ParameterError, match='beam_length'):
        SphereParams.uniform_beam(beam_length=0.15)
    with pytest.raises(ParameterError):
        SphereParams(gravity=float('nan'))


def test_state_layout_and_round_trip():
    assert STATE_SIZE == 13
    idx = np.arange(13)
    assert [list(idx[s]) for s in (POS, QUAT, OMEGA, Q, QDOT)] == [
        [0, 1], [2, 3, 4, 5], [6, 7, 8], [9, 10], [11, 12]]
    rng = np.random.default_rng(0)
    x = rng.normal(size=13)
    x[QUAT] /= np.linalg.norm(x[QUAT])
    x[10] = 0.3
    assert np.allclose(SphereState.from_array(x).to_array(), x, atol=1e-15)
    s = SphereState(quaternion=np.array([0.0, 0.0, 0.0, 1.1]))
    assert np.allclose(s.quaternion, [0, 0, 0, 1]), 'the quaternion is normalised'


def test_state_validation():
    with pytest.raises(InvalidInputError, match='shape'):
        SphereState.from_array(np.zeros(12))
    with pytest.raises(InvalidInputError, match='unit'):
        SphereState(quaternion=np.array([0.0, 0.0, 0.0, 3.0]))
    with pytest.raises(InvalidInputError, match='finite'):
        SphereState(omega=np.array([np.nan, 0.0, 0.0]))
    with pytest.raises(InvalidInputError, match='singularity'):
        SphereState(q=np.array([0.0, math.pi / 2]))


def test_at_rest_hangs_the_pendulum_straight_down_for_any_orientation():
    rng = np.random.default_rng(1)
    for _ in range(50):
        quat = rng.normal(size=4)
        s = SphereState.at_rest(0.3, -0.1, quaternion=quat)
        if abs(math.cos(s.q[1])) < 1e-3:
            continue
        assert np.allclose(pendulum_axis(s.quaternion, s.q), [0, 0, -1], atol=1e-12)
        assert np.array_equal(s.position, [0.3, -0.1])
        assert not s.omega.any() and not s.q_dot.any()
