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


"""Smooth contact curves and their time laws (core/reference/curve.py)."""

import math

import numpy as np
import pytest

from ros_sphere_robot.core.errors import PathError
from ros_sphere_robot.core.reference.curve import fit_curve, round_corners, time_law


def _circle(radius, n, turn=0.5 * math.pi):
    th = np.linspace(0.0, turn, n)
    return np.column_stack([radius * np.sin(th), radius * (1.0 - np.cos(th))])


def test_a_dense_circle_is_fitted_with_its_curvature_through_its_end_points():
    pts = _circle(0.5, 80)
    curve = fit_curve(pts, 0.01, 0.4, 0.3)
    np.testing.assert_allclose(curve.position[0], pts[0], atol=1e-12)
    np.testing.assert_allclose(curve.position[-1], pts[-1], atol=1e-12)
    assert curve.deviation_m < 0.01
    # smoothing moves the arc by at most the deviation: its length by that over the radius
    assert curve.length == pytest.approx(0.25 * math.pi, rel=curve.deviation_m / 0.5)
    middle = (curve.s > 0.2 * curve.length) & (curve.s < 0.8 * curve.length)
    # FITPACK spends the smoothing budget (RMS 5 mm) in a gentle ripple: a few per cent
    np.testing.assert_allclose(curve.curvature[middle], 2.0, rtol=0.05)
    turned = np.interp(0.8 * curve.length, curve.s, curve.heading) \
        - np.interp(0.2 * curve.length, curve.s, curve.heading)
    assert turned == pytest.approx(0.6 * 0.5 * math.pi, abs=math.radians(2.0))
    # a path ending mid-curve is continued along its end chord for the fit: the end heading
    # falls short of the circle's by some degrees (a documented limit of the fit)
    end_turn = curve.heading[-1] - curve.heading[0]
    assert 0.5 * math.pi - math.radians(8.0) < end_turn <= 0.5 * math.pi + 0.01
    # arc length, heading and position agree: the tangent is the derivative of the position
    tangent = np.gradient(curve.position, curve.s, axis=0)
    np.testing.assert_allclose(tangent[1:-1], np.column_stack(
        [np.cos(curve.heading), np.sin(curve.heading)])[1:-1], atol=1e-3)


def test_noise_is_smoothed_within_the_tolerance():
    rng = np.random.default_rng(3)
    line = np.column_stack([np.linspace(0.0, 2.0, 200), np.zeros(200)])
    noisy = line + np.vstack([[0.0, 0.0], rng.normal(0.0, 0.002, (198, 2)), [0.0, 0.0]])
    curve = fit_curve(noisy, 0.01, 0.4, 0.3)
    assert np.abs(curve.position[:, 1]).max() < 0.01, 'within the tolerance of the line'
    assert np.abs(curve.curvature).max() < 0.5, 'the jitter leaves no tight curve'


def test_corners_of_a_sparse_polyline_are_rounded_with_continuous_curvature():
    poly = np.array([[0.0, 0.0], [1.0, 0.0], [1.0, 1.0]])
    s, pos, psi, kap = round_corners(poly, 0.4, 0.3, 1e-3)
    assert s[-1] < 2.0 and psi[-1] == pytest.approx(0.5 * math.pi)
    assert abs(kap[0]) < 1e-12 and abs(kap[-1]) < 1e-12
    assert np.abs(np.diff(kap)).max() < 0.1, 'no jump of curvature at the corner ends'
    curve = fit_curve(poly, 0.01, 0.4, 0.3)
    np.testing.assert_allclose(curve.position[-1], [1.0, 1.0], atol=1e-12)
    assert 0.05 < curve.deviation_m < 0.3, 'the corner is cut, by about the corner size'


def test_malformed_curves_are_refused():
    with pytest.raises(PathError):
        fit_curve(np.array([[0.0, 0.0]]), 0.01, 0.4, 0.3)
    with pytest.raises(PathError, match='zero-length'):
        fit_curve(np.array([[0.0, 0.0], [0.0, 0.0], [1.0, 0.0]]), 0.01, 0.4, 0.3)


def test_the_time_law_is_rest_to_rest_within_its_limits_and_slows_for_curves():
    curve = fit_curve(np.vstack([[0.0, 0.0], np.column_stack(
        [np.linspace(0.01, 1.0, 100), np.zeros(100)]), _circle(0.3, 60)[1:] + [1.0, 0.0]]),
        0.01, 0.4, 0.3)
    law = time_law(curve, 0.5, 0.25, 0.1, 0.4, 0.005)
    assert law.s[0] == 0.0 and law.s[-1] == pytest.approx(curve.length, abs=1e-9)
    assert law.s_dot[0] == 0.0 and law.s_dot[-1] == 0.0
    assert np.all(np.diff(law.s) >= 0.0), 'never backwards'
    assert law.s_dot.max() <= 0.5 * (1.0 + 1e-4)
    assert np.abs(law.s_ddot).max() <= 0.25 * 1.01
    _, _, kappa = curve.at(law.s)
    lateral = law.s_dot ** 2 * np.abs(kappa)
    assert lateral.max() <= 0.1 * 1.05, f'lateral acceleration {lateral.max():.3f} m/s^2'
    inner = (law.s > 0.05 * curve.length) & (law.s < 0.95 * curve.length)
    assert law.s_dot[inner].min() > 0.05, 'it never stops on the way'
    assert law.duration == pytest.approx(law.dt * (len(law.s) - 1))
