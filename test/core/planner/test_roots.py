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

"""Scalar root finders on known brackets: Brent, the Hermite start, safeguarded Newton."""

import math

import pytest

from ros_sphere_robot.core.errors import ConvergenceError
from ros_sphere_robot.core.planner.roots import brent_root, hermite_root, newton_bracketed


def test_brent_root_finds_the_root_and_short_cuts_exact_ends():
    def f(x):
        return math.cos(x) - x

    root = brent_root(f, 0.0, 1.0, f(0.0), f(1.0), 1e-14)
    assert abs(f(root)) < 1e-14
    assert root == pytest.approx(0.7390851332151607, abs=1e-14)
    assert brent_root(f, 0.2, 0.9, 0.0, f(0.9), 1e-12) == 0.2, 'a zero end value is the root'
    assert brent_root(f, 0.2, 0.9, f(0.2), 0.0, 1e-12) == 0.9
    with pytest.raises(ConvergenceError, match='does not change sign'):
        brent_root(f, 0.0, 0.5, f(0.0), f(0.5), 1e-12)


def test_hermite_root_is_exact_for_a_cubic_residual():
    """The cubic Hermite interpolant of a cubic is the cubic itself: its root is exact."""
    def r(x):
        return x**3 + x - 3.0

    def d(x):
        return 3.0 * x**2 + 1.0

    lo, hi = 0.5, 2.0
    x = hermite_root(lo, hi, r(lo), r(hi), d(lo), d(hi))
    assert abs(r(x)) < 1e-12
    # a linear residual: the secant start is already the root
    assert hermite_root(0.0, 4.0, -1.0, 3.0, 1.0, 1.0) == pytest.approx(1.0, abs=1e-15)


def test_newton_bracketed_converges_and_falls_back_to_bisection():
    def fun(x):
        return x**3 - 2.0, 3.0 * x**2

    x = newton_bracketed(fun, 0.0, 2.0, -2.0, 6.0, 1e-13, 1.9)
    assert abs(x**3 - 2.0) <= 1e-13
    assert newton_bracketed(fun, 0.0, 2.0, -2.0, 0.0, 1e-13, 1.0) == 2.0, 'r(hi) = 0: hi'
    # a wrong (zero) derivative forces bisection steps, which still converge
    x = newton_bracketed(lambda v: (v - 0.3, 0.0), 0.0, 1.0, -0.3, 0.7, 1e-12, 0.9)
    assert x == pytest.approx(0.3, abs=1e-12)
    # a start outside the bracket is replaced by the secant point
    x = newton_bracketed(fun, 1.0, 2.0, -1.0, 6.0, 1e-13, 5.0)
    assert x == pytest.approx(2.0 ** (1.0 / 3.0), abs=1e-12)
