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

"""Tests of the rotation helpers and the contact coordinates (Montana's equations (2.2))."""

import math

import numpy as np
import pytest
from ros_sphere_robot.core import kinematics as kin
from ros_sphere_robot.core.errors import InvalidInputError
from scipy.spatial.transform import Rotation


def random_quat(rng):
    q = rng.normal(size=4)
    return q / np.linalg.norm(q)


def test_quaternion_matrix_conventions_match_scipy():
    rng = np.random.default_rng(0)
    for _ in range(50):
        q = random_quat(rng)
        assert np.allclose(kin.quat_to_matrix(q), Rotation.from_quat(q).as_matrix(), atol=1e-14)
        back = kin.matrix_to_quat(kin.quat_to_matrix(q))
        assert np.allclose(back, q if q[3] >= 0 else -q, atol=1e-13)
        a, b = random_quat(rng), random_quat(rng)
        assert np.allclose(kin.quat_to_matrix(kin.quat_multiply(a, b)),
                           kin.quat_to_matrix(a) @ kin.quat_to_matrix(b), atol=1e-14)
        assert np.allclose(kin.quat_multiply(q, kin.quat_conjugate(q)), [0, 0, 0, 1],
                           atol=1e-15)
        rv = rng.normal(size=3)
        assert np.allclose(kin.quat_to_matrix(kin.quat_from_rotvec(rv)),
                           Rotation.from_rotvec(rv).as_matrix(), atol=1e-14)
        rv = rv / np.linalg.norm(rv) * rng.uniform(0, 3.0)
        assert np.allclose(kin.quat_to_rotvec(kin.quat_from_rotvec(rv)), rv, atol=1e-12)
    assert np.allclose(kin.quat_from_rotvec(np.zeros(3)), [0, 0, 0, 1])
    assert np.allclose(kin.rot_z(0.3), Rotation.from_euler('z', 0.3).as_matrix())
    assert np.allclose(kin.rot_y(0.3), Rotation.from_euler('y', 0.3).as_matrix())
    assert np.allclose(kin.rot_x(0.3), Rotation.from_euler('x', 0.3).as_matrix())


def test_quaternion_rate_is_world_axes_angular_velocity():
    # R_dot = [omega]x R for omega in floor axes.
    rng = np.random.default_rng(1)
    for _ in range(20):
        q = random_quat(rng)
        w = rng.normal(size=3)
        qd = kin.quat_derivative(q, w)
        eps = 1e-6
        rdot = (kin.quat_to_matrix(q + eps * qd) - kin.quat_to_matrix(q - eps * qd)) / (2 * eps)
        skew = np.array([[0, -w[2], w[1]], [w[2], 0, -w[0]], [-w[1], w[0], 0]])
        assert np.allclose(rdot, skew @ kin.quat_to_matrix(q), atol=1e-8)


def test_contact_coordinates_round_trip_and_definition():
    rng = np.random.default_rng(2)
    for _ in range(50):
        c = np.array([*rng.normal(size=2), rng.uniform(-3, 3), rng.uniform(-1.4, 1.4),
                      rng.uniform(-3, 3)])
        pos, q = kin.contact_to_pose(c)
        rot = kin.quat_to_matrix(q)
        assert np.allclose(rot.T, kin.rot_y(c[2]) @ kin.rot_x(c[3]) @ kin.rot_z(c[4]),
                           atol=1e-13), 'R_shell = (R_y(u_o) R_x(v_o) R_z(psi))^T'
        assert np.allclose(kin.contact_coordinates(pos, q), c, atol=1e-11)
        # (2.1): the contact point (floor -R e_z) seen in the shell frame
        rho = rot.T @ np.array([0.0, 0.0, -1.0])
        expected = kin.rot_y(c[2]) @ kin.rot_x(c[3]) @ np.array([0.0, 0.0, -1.0])
        # R_z(psi) leaves e_z fixed, so the contact point on the sphere is R_y(u_o) R_x(v_o)(-e_z)
        assert np.allclose(rho, expected, atol=1e-13)


def test_montana_equations_hold_for_the_quaternion_kinematics():
    # Differentiate the contact coordinates of the integrated pose (p_dot = R (w_y, -w_x),
    # quaternion rate from omega) and compare with (2.2) as printed.
    rng = np.random.default_rng(3)
    radius = 0.1
    for _ in range(50):
        c = np.array([*rng.normal(size=2), rng.uniform(-3, 3), rng.uniform(-1.2, 1.2),
                      rng.uniform(-3, 3)])
        pos, q = kin.contact_to_pose(c)
        w = rng.normal(size=3)
        pdot = radius * np.array([w[1], -w[0]])
        qd = kin.quat_derivative(q, w)
        eps = 1e-6
        plus = kin.contact_coordinates(pos + eps * pdot, q + eps * qd)
        minus = kin.contact_coordinates(pos - eps * pdot, q - eps * qd)
        diff = plus - minus
        diff[2:] = (diff[2:] + math.pi) % (2 * math.pi) - math.pi
        rates = diff / (2 * eps)
        assert np.allclose(rates, kin.montana_rates(c, w, radius), atol=1e-7), (
            "Montana's equations (2.2) must hold with R_shell = (R_y R_x R_z)^T")
    with pytest.raises(InvalidInputError, match='singular'):
        kin.montana_rates([0, 0, 0, math.pi / 2, 0], [1, 0, 0], radius)


def test_thesis_state_round_trip():
    rng = np.random.default_rng(5)
    for _ in range(20):
        x = rng.normal(size=13)
        x[2:6] = random_quat(rng)
        if x[5] < 0:
            x[2:6] *= -1.0
        z = kin.thesis_state(x)
        assert z.shape == (12,) and np.array_equal(z[5:], x[6:])
        assert np.allclose(kin.state_from_thesis(z), x, atol=1e-12)


def test_pendulum_direction_and_gimbal_inverse():
    rng = np.random.default_rng(4)
    for _ in range(30):
        q = np.array([rng.uniform(-3, 3), rng.uniform(-1.5, 1.5)])
        d = kin.pendulum_direction_shell(q)
        assert np.allclose(d, kin.rot_y(q[0]) @ kin.rot_x(q[1]) @ [0, 0, -1], atol=1e-15)
        assert np.allclose(kin.gimbal_from_direction(d), q, atol=1e-10)
        quat = random_quat(rng)
        axes = kin.gimbal_axes(quat, q[0])
        assert abs(axes[:, 0] @ axes[:, 1]) < 1e-14, 'the gimbal axes are orthogonal'
        assert np.allclose(kin.pendulum_axis(quat, q), kin.quat_to_matrix(quat) @ d)
    assert np.allclose(kin.centre_velocity([1.0, 2.0, 3.0], 0.1), [0.2, -0.1, 0.0])


def test_bad_inputs_raise():
    with pytest.raises(InvalidInputError, match='quat'):
        kin.quat_to_matrix([0, 0, 0])
    with pytest.raises(InvalidInputError, match='non-zero'):
        kin.quat_to_matrix([0, 0, 0, 0])
    with pytest.raises(InvalidInputError, match='finite'):
        kin.quat_derivative([0, 0, 0, 1], [np.nan, 0, 0])


def test_unchecked_batch_helpers_match_scipy_and_the_checked_ones():
    rng = np.random.default_rng(7)
    rot = Rotation.random(50, random_state=3)
    q = rot.as_quat()
    np.testing.assert_allclose(kin.quats_to_matrices(q), rot.as_matrix(), atol=1e-14)
    np.testing.assert_allclose(kin.quats_to_matrices(q[4]), kin.quat_to_matrix(q[4]),
                               atol=1e-15)
    other = Rotation.random(50, random_state=4)
    np.testing.assert_allclose(kin.quats_to_matrices(kin.quats_multiply(q, other.as_quat())),
                               (rot * other).as_matrix(), atol=1e-14)
    np.testing.assert_allclose(kin.quats_multiply(q[0], q[1]), kin.quat_multiply(q[0], q[1]),
                               atol=1e-15)
    rv = rot.as_rotvec()
    np.testing.assert_allclose(kin.quats_to_rotvecs(q), rv, atol=1e-12)
    back = kin.quats_from_rotvecs(rv)
    np.testing.assert_allclose(np.abs(np.sum(back * q, axis=1)), 1.0, atol=1e-13)
    tiny = rng.normal(size=(5, 3)) * 1e-10
    np.testing.assert_allclose(kin.quats_from_rotvecs(tiny),
                               Rotation.from_rotvec(tiny).as_quat(), atol=1e-20)
    np.testing.assert_allclose(kin.quats_to_matrices(kin.quats_multiply(
        q, kin.quats_conjugate(q))), np.broadcast_to(np.eye(3), (50, 3, 3)), atol=1e-14)
    for m, qq in zip(rot.as_matrix(), q):
        out = kin.matrix_to_quat_unchecked(m)
        assert out[3] >= 0.0
        np.testing.assert_allclose(out, qq * np.sign(qq[3]), atol=1e-14)


def test_orientation_error_keeps_small_angles_and_wrap_angle():
    q = Rotation.random(random_state=2)
    for angle in (1e-9, 1e-7, 1e-3, 3.0):
        tilted = (Rotation.from_rotvec([angle, 0.0, 0.0]) * q).as_quat()
        assert kin.orientation_error(tilted, q.as_quat()) == pytest.approx(angle, rel=1e-6), (
            'atan2, not acos: a 1e-9 rad error is not rounded to zero')
    assert kin.orientation_error(q.as_quat(), -q.as_quat()) == pytest.approx(0.0, abs=1e-12)
    np.testing.assert_allclose(kin.wrap_angle([math.pi, -math.pi, 3 * math.pi / 2, 0.1]),
                               [-math.pi, -math.pi, -math.pi / 2, 0.1], atol=1e-15)


def test_scalar_quaternion_matrix_equals_the_vectorised_one():
    rng = np.random.default_rng(7)
    for _ in range(200):
        q = rng.normal(size=4) * rng.uniform(0.5, 2.0)    # not unit: normalised implicitly
        np.testing.assert_allclose(np.reshape(kin.quat_matrix_scalar(*q), (3, 3)),
                                   kin.quat_to_matrix(q), atol=1e-14)
