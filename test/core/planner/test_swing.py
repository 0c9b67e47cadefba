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

"""Swing shapes: the B(4, 4) swing and the odd basis of the optimised swing."""

import math

import numpy as np
import pytest

from ros_sphere_robot.core.planner.swing import (LINEAR_GAIN, N_BASIS, swing_basis, SWING_PEAK,
                                                 swing_shape)


def test_swing_shape():
    x = np.linspace(0, 1, 2001)
    s, s1, s2, _ = swing_shape(x)
    assert np.max(s) == pytest.approx(1.0, abs=1e-6), 's is normalised to a peak of 1'
    assert float(swing_shape(SWING_PEAK)[1]) == pytest.approx(0.0, abs=1e-12)
    np.testing.assert_allclose(s, -s[::-1], atol=1e-14, err_msg='s is odd about x = 1/2')
    # s = B_ddot(4, 4, x) T^2 / LINEAR_GAIN with B_ddot (2.36) = 420 x^2 (1-x)^2 (1-2x) / T^2.
    np.testing.assert_allclose(LINEAR_GAIN * s, 420 * x**2 * (1 - x)**2 * (1 - 2 * x),
                               atol=1e-12)
    assert LINEAR_GAIN == pytest.approx(7.5132, abs=1e-4)
    assert s[0] == s1[0] == 0.0 and s2[0] != 0.0, 'theta_ddot jumps at the start (u(0) != 0)'


def test_swing_basis_is_odd_rest_to_rest_and_starts_with_s():
    x = np.linspace(0.0, 1.0, 1001)
    b = swing_basis(x)
    assert b.shape == (N_BASIS, 4, x.size)
    np.testing.assert_allclose(b[0], np.stack(swing_shape(x)), atol=1e-12,
                               err_msg='b_0 is the B(4, 4) swing s and its derivatives')
    for j in range(N_BASIS):
        np.testing.assert_allclose(b[j, 0], -b[j, 0, ::-1], atol=1e-12, err_msg='odd about 1/2')
        assert b[j, 0, 0] == b[j, 1, 0] == 0.0 and abs(b[j, 0, -1]) < 1e-12, 'rest at the ends'
        # independently: -25 sqrt(5) x^2 (1-x)^2 L_{2j+1}(2x - 1) as a numpy Legendre series
        bump = np.polynomial.Polynomial([0.0, 0.0, 1.0, -2.0, 1.0])
        ref = -25 * math.sqrt(5) * bump * np.polynomial.Legendre.basis(
            2 * j + 1, domain=[0.0, 1.0]).convert(kind=np.polynomial.Polynomial)
        for d in range(4):
            np.testing.assert_allclose(b[j, d], ref.deriv(d)(x) if d else ref(x),
                                       atol=1e-9 * np.abs(b[j, d]).max())
