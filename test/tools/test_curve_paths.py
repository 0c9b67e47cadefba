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


"""The three measured curved paths (tools/curve_paths.py) are what their names say."""

import math

import numpy as np
import pytest

from ros_sphere_robot.tools.curve_paths import (figure_eight, nav2_corner, PATHS,
                                                quarter_circle_line)


def _length(pts):
    full = np.vstack([[0.0, 0.0], pts])
    return float(np.hypot(*np.diff(full, axis=0).T).sum())


def test_every_path_starts_at_the_origin_heading_along_x():
    for name, make in PATHS.items():
        pts = make()
        first = pts[0] / np.linalg.norm(pts[0])
        assert np.linalg.norm(pts[0]) < 0.02 and first[0] > 0.99, name


def test_the_quarter_circle_and_its_line():
    pts = quarter_circle_line()
    np.testing.assert_allclose(pts[-1], [0.5, 1.5])
    arc = pts[pts[:, 1] <= 0.5]
    np.testing.assert_allclose(np.hypot(arc[:, 0], arc[:, 1] - 0.5), 0.5, atol=1e-12)
    assert _length(pts) == pytest.approx(0.25 * math.pi + 1.0, rel=2e-3)


def test_the_figure_eight_is_2_m_long_and_closes():
    pts = figure_eight()
    np.testing.assert_allclose(pts[-1], [0.0, 0.0])
    turn = np.array([[math.sqrt(0.5), math.sqrt(0.5)], [-math.sqrt(0.5), math.sqrt(0.5)]])
    back = pts @ turn      # undo the 45 deg turn: x in [-1, 1], y in [-0.5, 0.5]
    assert np.ptp(back[:, 0]) == pytest.approx(2.0, rel=1e-3)
    assert np.ptp(back[:, 1]) == pytest.approx(1.0, rel=1e-3)
    assert np.any(back[:, 0] > 0.9) and np.any(back[:, 0] < -0.9), 'both lobes'


def test_the_nav2_like_path_has_200_poses_around_a_corner_and_is_seeded():
    pts = nav2_corner()
    assert pts.shape == (200, 2)
    np.testing.assert_allclose(pts[-1], [1.9, 0.4 + 0.9], atol=1e-12)
    np.testing.assert_array_equal(pts, nav2_corner(), err_msg='seeded: the same path')
    spacing = np.hypot(*np.diff(pts, axis=0).T)
    assert 0.005 < spacing.min() and spacing.max() < 0.03
