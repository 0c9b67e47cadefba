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

"""core/_numerics_kernels.py: the shared compiled rotation, cross product and small solves."""

import numpy as np
import pytest

from ros_sphere_robot.core import _numerics_kernels as K
from ros_sphere_robot.core.kinematics import quat_to_matrix


def test_rotation_equals_the_checked_conversion_and_normalises_implicitly():
    rng = np.random.default_rng(3)
    for _ in range(20):
        q = rng.normal(size=4)
        expected = quat_to_matrix(q)          # normalises, then converts
        rot = np.empty((3, 3))
        K.rotation_into(*(q * 2.7), rot)       # a non-unit quaternion: same rotation
        np.testing.assert_allclose(rot, expected, atol=1e-14)
        np.testing.assert_allclose(np.array(K.rotation_scalars(*q)).reshape(3, 3), expected,
                                   atol=1e-14)
        np.testing.assert_allclose(rot @ rot.T, np.eye(3), atol=1e-13)


def test_cross_product():
    rng = np.random.default_rng(4)
    for _ in range(10):
        a, b = rng.normal(size=3), rng.normal(size=3)
        np.testing.assert_allclose(K.cross(a, b), np.cross(a, b), atol=1e-15)


@pytest.mark.parametrize('n', [2, 3, 5])
def test_solves_equal_lapack_and_leave_or_consume_their_inputs(n):
    rng = np.random.default_rng(n)
    A = rng.normal(size=(n, n)) + n * np.eye(n)
    A[[0, n - 1]] = A[[n - 1, 0]]                  # a row swap: pivoting is exercised
    B = rng.normal(size=(n, 3))
    A0, B0 = A.copy(), B.copy()
    X = K.solve(A, B)
    np.testing.assert_allclose(X, np.linalg.solve(A0, B0), rtol=1e-12, atol=1e-12)
    np.testing.assert_array_equal(A, A0)
    np.testing.assert_array_equal(B, B0)
    b = B0[:, 0].copy()
    out = np.empty(n)
    K.solve_inplace(A.copy(), b, out)
    np.testing.assert_allclose(out, np.linalg.solve(A0, B0[:, 0]), rtol=1e-12, atol=1e-12)


def test_a_singular_matrix_gives_nan_not_an_exception():
    A = np.array([[1.0, 2.0], [2.0, 4.0]])
    x = K.solve(A, np.array([[1.0], [1.0]]))
    assert not np.all(np.isfinite(x)), 'the callers detect a singular solve by its NaN/Inf'
