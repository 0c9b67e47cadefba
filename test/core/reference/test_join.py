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


"""The curve of a splice (core/reference/join.py): the old curve kept, then joined in G2."""

import math

import numpy as np
import pytest

from ros_sphere_robot.core.errors import PathError
from ros_sphere_robot.core.reference import ContinuousOptions
from ros_sphere_robot.core.reference.curve import fit_curve
from ros_sphere_robot.core.reference.join import check_turns, continue_curve, LEAD_M, old_at
from ros_sphere_robot.tools.curve_paths import quarter_circle_line

OPTIONS = ContinuousOptions()


@pytest.fixture(scope='module')
def old():
    return fit_curve(np.vstack([[0.0, 0.0], quarter_circle_line()]), 0.01, 0.4, 0.3)


def test_past_its_end_the_old_curve_goes_on_along_its_last_circle(old):
    s = old.length + np.array([0.0, 0.05, 0.1])
    pos, tan, kap = old_at(old, s)
    np.testing.assert_allclose(pos[0], old.position[-1], atol=1e-12)
    np.testing.assert_allclose(kap, old.curvature[-1])
    step = np.diff(pos, axis=0)
    np.testing.assert_allclose(np.hypot(*step.T), 0.05, rtol=1e-3)
    turned = math.atan2(tan[-1, 1], tan[-1, 0]) - old.heading[-1]
    assert turned == pytest.approx(0.1 * old.curvature[-1], abs=1e-9)


def test_the_new_curve_keeps_the_old_one_then_joins_the_new_path_continuously(old):
    s_keep, s_from = 0.6, 0.5
    new_path = np.array([[0.55, 0.9], [0.75, 1.6]])      # from the arc, bearing a little right
    curve, s0 = continue_curve(old, s_keep, s_from, np.vstack([[0.45, 0.2], new_path]),
                               OPTIONS)
    assert s0 <= s_from
    kept = curve.s <= s_keep - s0
    np.testing.assert_allclose(curve.position[kept],
                               old.at(curve.s[kept] + s0)[0], atol=1e-12)
    np.testing.assert_allclose(curve.position[-1], new_path[-1], atol=1e-9)
    # G2: no jump of position, heading or curvature anywhere (1 mm grid)
    ds = np.diff(curve.s)
    assert np.hypot(*np.diff(curve.position, axis=0).T).max() <= 1.01 * ds.max()
    assert np.abs(np.diff(curve.heading)).max() < 0.01
    assert np.abs(np.diff(curve.curvature)).max() < 0.1
    check_turns(curve, OPTIONS)


def test_a_goal_on_the_committed_stretch_and_tight_curves_are_refused(old):
    s_keep = 0.6
    end_of_lead = old.at(np.array([s_keep + LEAD_M]))[0][0]
    with pytest.raises(PathError, match='committed'):
        continue_curve(old, s_keep, 0.5, np.vstack([[0.45, 0.2], end_of_lead + 0.005]),
                       OPTIONS)
    tight = fit_curve(np.array([[0.0, 0.0], [0.3, 0.0], [0.3, 0.3]]), 0.01, 0.1, 0.03)
    with pytest.raises(PathError, match='min_turn_radius_m'):
        check_turns(tight, OPTIONS)
