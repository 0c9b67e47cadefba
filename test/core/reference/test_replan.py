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


"""Replanning a moving continuous plan (core/reference/replan.py): splice, stop, or after end."""

import numpy as np
import pytest

from ros_sphere_robot.core.errors import PathError
from ros_sphere_robot.core.harness import run_closed_loop
from ros_sphere_robot.core.model import SphereParams, SphereState
from ros_sphere_robot.core.planner import PlanLimits
from ros_sphere_robot.core.reference import plan_continuous, ReferenceOptions
from ros_sphere_robot.core.reference.replan import replan_continuous
from ros_sphere_robot.tools.curve_paths import quarter_circle_line

PARAMS = SphereParams()
LIMITS = PlanLimits(max_swing_rad=0.2, max_swing_rate_rad_s=2.0, min_duration_s=0.2,
                    max_duration_s=4.0)
GIMBAL = ReferenceOptions(max_gimbal_rate_rad_s=24.0)


@pytest.fixture(scope='module')
def old():
    return plan_continuous(SphereState.at_rest(), quarter_circle_line(), PARAMS, LIMITS,
                           reference=GIMBAL)


class Chain:
    """The old plan until the splice, then the pieces at their offsets (one reference)."""

    def __init__(self, old, t_splice, pieces):
        self.parts = [(0.0, old)] + [(t_splice + off, p) for off, p in pieces]
        self.duration = self.parts[-1][0] + self.parts[-1][1].duration

    def sample(self, t):
        start, plan = [(s, p) for s, p in self.parts if s <= t][-1]
        return plan.sample(t - start)


def _replan(old, t_splice, goal):
    return replan_continuous(old, t_splice, goal, PARAMS, LIMITS, reference=GIMBAL)


def test_a_path_joinable_while_moving_is_spliced_on(old):
    r = _replan(old, 1.8, [[1.0, 0.8], [1.4, 1.0]])
    assert r.how == 'spliced' and r.why == '' and len(r.pieces) == 1
    assert r.pieces[0][0] == 0.0


def test_a_path_behind_the_robot_is_rolled_after_a_stop_on_its_curve(old):
    """The robot brakes along its curve (continuously), then rolls the new path from rest."""
    t_s, goal = 1.15, np.array([-0.5, 0.0])
    r = _replan(old, t_s, [goal])
    assert r.how == 'braked' and 'cannot be joined' in r.why, r.why
    (z, brake), (off, fresh) = r.pieces
    assert z == 0.0 and off == pytest.approx(brake.duration)
    a, b = old.sample(t_s), brake.sample(0.0)
    np.testing.assert_allclose(b.position, a.position, atol=1e-8)
    np.testing.assert_allclose(b.omega, a.omega, atol=1e-7)
    end = brake.sample(brake.duration)
    assert np.linalg.norm(end.omega[:2]) < 1e-9, 'the brake ends at rest'
    on_curve = np.min(np.hypot(*(old.curve.position - end.position).T))
    assert on_curve < 1e-3, f'it stops on its curve ({on_curve:.2g} m off)'
    np.testing.assert_allclose(fresh.sample(0.0).position, end.position, atol=1e-9)
    np.testing.assert_allclose(fresh.sample(fresh.duration).position, goal, atol=1e-9)
    chain = Chain(old, t_s, r.pieces)
    res = run_closed_loop(chain, PARAMS, settle_s=2.0)
    m = res.metrics(PARAMS.shell_radius)
    assert m.max_tracking_error < 0.02
    assert np.hypot(*(res.state[-1, :2] - goal)) < 0.005


def test_near_its_end_the_new_path_is_planned_from_the_old_plans_end(old):
    t_s = old.duration - 1.2
    r = _replan(old, t_s, [[0.5, 0.8]])      # back along the line: not while moving
    assert 'cannot be joined' in r.why, r.why
    assert r.how == 'after_end' and len(r.pieces) == 1
    off, fresh = r.pieces[0]
    assert off == pytest.approx(old.duration - t_s)
    np.testing.assert_allclose(fresh.sample(0.0).position, old.sample(old.duration).position,
                               atol=1e-9)


def test_a_path_that_cannot_be_rolled_even_from_rest_is_refused(old):
    # a dense right-angle corner ahead: smoothed within 1 cm it turns on about 2 cm
    ahead = np.column_stack([np.full(100, 0.5), np.linspace(1.51, 2.5, 100)])
    across = np.column_stack([np.linspace(0.51, 1.5, 100), np.full(100, 2.5)])
    with pytest.raises(PathError, match='min_turn_radius_m'):
        _replan(old, 5.0, np.vstack([ahead, across]))
    with pytest.raises(PathError):
        _replan(old, 5.0, [[np.nan, 1.0]])
