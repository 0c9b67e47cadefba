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

"""The analytic reference of a polyline (core/reference/trajectory.py)."""

import numpy as np

from ros_sphere_robot.core.planner import PlanLimits
from ros_sphere_robot.core.reference import plan_polyline, ReferenceOptions

from .common import PARAMS, POLYLINE, START


def test_references_are_continuous_at_segment_boundaries(polyline_traj):
    traj = polyline_traj
    assert traj.n_segments == 3
    for k, tb in enumerate(traj.segment_boundaries):
        left = traj.sample(tb, 'left')
        right = traj.sample(tb, 'right')
        for name in ('position', 'quaternion', 'omega', 'q', 'q_dot'):
            np.testing.assert_allclose(getattr(left, name), getattr(right, name), atol=1e-9,
                                       err_msg=f'{name} must be continuous at t = {tb}')
        np.testing.assert_allclose(right.position, traj.vertices[k], atol=1e-12)
        assert np.abs(right.omega).max() < 1e-9 and np.abs(right.q_dot).max() < 1e-9, \
            'rest at every vertex'
        # one microsecond either side: no jump beyond what the rates allow
        a, b = traj.sample(tb - 1e-6), traj.sample(tb + 1e-6)
        assert np.abs(a.q - b.q).max() < 1e-4 and np.abs(a.position - b.position).max() < 1e-9


def test_rest_is_held_before_start_and_after_end(polyline_traj):
    traj = polyline_traj
    for t, k in ((-1.0, 0), (traj.duration, -1), (traj.duration + 5.0, -1)):
        s = traj.sample(t)
        np.testing.assert_allclose(s.position, traj.vertices[k], atol=1e-12)
        for name in ('omega', 'omega_dot', 'q_dot', 'q_ddot'):
            assert np.abs(getattr(s, name)).max() == 0.0, f'{name} at rest at t = {t}'
        assert np.abs(s.tau_ff).max() < 1e-12, 'a hanging pendulum needs no torque'
    assert traj.sample(-1.0).segment == 0
    assert traj.sample(traj.duration + 1.0).segment == traj.n_segments - 1


def test_scalar_sample_matches_sample_many(planner):
    traj = plan_polyline(START, POLYLINE, PARAMS, options=ReferenceOptions(dwell_s=0.1),
                         planner=planner)
    ts = np.concatenate([np.linspace(-0.2, traj.duration + 0.2, 97), traj.jump_times()])
    for side in ('right', 'left'):
        many = traj.sample_many(ts, side)
        for k, t in enumerate(ts):
            one = traj.sample(t, side)
            for name in ('position', 'quaternion', 'omega', 'omega_dot', 'q', 'q_dot',
                         'q_ddot', 'tau_ff', 'residual'):
                np.testing.assert_allclose(getattr(one, name), getattr(many, name)[k],
                                           atol=1e-13, err_msg=f'{name} at t = {t} ({side})')
            assert one.segment == many.segment[k]


def test_every_swing_end_is_a_rest_point(planner):
    """A long segment split into swings of at most max_duration_s rests between them."""
    limits = PlanLimits(max_swing_rad=0.6, max_duration_s=4.0)
    traj = plan_polyline(START, [[5.0, 0.0]], PARAMS, limits, planner=planner)
    assert traj.n_segments == 1 and traj.n_swings >= 2
    rest = traj.rest_times()
    assert len(rest) == traj.n_swings + 1 and rest[0] == 0.0 and rest[-1] == traj.duration
    assert np.max(np.diff(rest)) <= 4.0 + 1e-9, 'no rest point is more than a swing away'
    for t in rest:
        s = traj.sample(t)
        assert np.linalg.norm(s.omega) < 1e-9 and np.linalg.norm(s.q_dot) < 1e-9, (
            f'at rest at t = {t}: the shell still and the pendulum hanging still')
