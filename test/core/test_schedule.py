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

"""TrajectorySchedule: splicing plans in time at rest points (core/schedule.py)."""

import numpy as np
import pytest

from ros_sphere_robot.core.errors import InvalidInputError
from ros_sphere_robot.core.model import SphereParams, SphereState
from ros_sphere_robot.core.planner import PlanLimits
from ros_sphere_robot.core.reference import plan_polyline
from ros_sphere_robot.core.schedule import sample_times, TrajectorySchedule

NS = 1_000_000_000
PARAMS = SphereParams()


@pytest.fixture(scope='module')
def plans():
    first = plan_polyline(SphereState.at_rest(), [[0.3, 0.0], [0.3, 0.3]], PARAMS)
    end = first.sample(first.duration)
    start2 = SphereState(position=end.position, quaternion=end.quaternion, q=end.q)
    second = plan_polyline(start2, [[0.0, 0.3]], PARAMS)
    return first, second


def test_sample_times_cover_the_duration():
    np.testing.assert_allclose(sample_times(0.02, 200.0), [0.0, 0.005, 0.01, 0.015, 0.02])
    assert sample_times(0.0123, 200.0)[-1] == 0.0123, 'the end is always a sample'
    with pytest.raises(InvalidInputError):
        sample_times(-1.0, 200.0)
    with pytest.raises(InvalidInputError):
        sample_times(1.0, 0.0)


def test_rest_points_cuts_and_splicing(plans):
    first, second = plans
    sched = TrajectorySchedule()
    assert not sched
    t0 = 5 * NS
    sched.replace_after(0, t0, first)
    assert sched and sched.end_ns == t0 + round(first.duration * NS)
    rest = sched.rest_points_ns()
    np.testing.assert_array_equal(rest, t0 + np.round(first.segment_boundaries * NS))
    mid = t0 + round(0.5 * first.segment_boundaries[1] * NS)
    cut = sched.cut_time_ns(mid)
    assert cut == rest[1], 'the first rest point at or after the request'
    assert sched.cut_time_ns(sched.end_ns + 1) == sched.end_ns, 'none later: the end'
    # before the start: the first piece holds its initial rest with no torque
    before = sched.sample_at(t0 - NS)
    np.testing.assert_allclose(before.position, [0.0, 0.0], atol=1e-12)
    assert np.all(before.tau_ff == 0.0)
    # splice the second plan at the end of the first one: continuous at rest
    spliced = sched.copy()
    spliced.replace_after(sched.end_ns, sched.end_ns, second)
    assert len(sched.pieces) == 1 and len(spliced.pieces) == 2, 'copy leaves the original'
    at = spliced.sample_at(sched.end_ns)
    np.testing.assert_allclose(at.position, first.sample(first.duration).position, atol=1e-9)
    arrays = spliced.sample(t0, 200.0)
    assert arrays.t[0] == 0.0 and arrays.t[-1] == pytest.approx(
        (spliced.end_ns - t0) / NS, abs=1e-12)
    np.testing.assert_allclose(arrays.position[-1], [0.0, 0.3], atol=1e-6)
    assert arrays.segment.max() == first.n_segments + second.n_segments - 1, (
        'segments are counted across pieces')
    assert np.max(np.linalg.norm(np.diff(arrays.position, axis=0), axis=1)) < 0.01, (
        'no jump at the splice')
    # a cut inside the first piece drops what follows it
    spliced.replace_after(cut, cut, second)
    assert [s for s, _ in spliced.pieces] == [t0, cut]


def test_remaining_vertices_are_what_a_replan_after_a_stop_must_still_visit(plans):
    first, second = plans
    sched = TrajectorySchedule([(0, first)])
    cut = int(round(first.segment_boundaries[1] * NS))
    sched.replace_after(cut + 1, cut, second)  # keeps `first`, `second` starts at its rest point
    mid_first = int(round(0.5 * first.segment_boundaries[1] * NS))
    np.testing.assert_allclose(
        sched.remaining_vertices(mid_first), np.vstack([first.vertices[1], second.vertices[1:]]),
        atol=1e-12, err_msg='mid-swing: the end of the swing, then the next plan (the rest of '
                            'the first plan was superseded at its first rest point)')
    mid_second = cut + int(round(0.5 * second.segment_boundaries[1] * NS))
    np.testing.assert_allclose(sched.remaining_vertices(mid_second), second.vertices[1:],
                               atol=1e-12)
    assert sched.remaining_vertices(sched.end_ns).shape == (0, 2), 'nothing left at the end'
    assert TrajectorySchedule().remaining_vertices(0).shape == (0, 2)
    full = TrajectorySchedule([(0, first)])
    np.testing.assert_allclose(full.remaining_vertices(-5), first.vertices[1:], atol=1e-12,
                               err_msg='before the start: every vertex after the start')


def test_a_new_plan_waits_at_most_one_swing_for_its_rest_point():
    """The preemption bound: with swings of at most 4 s the next rest point is <= 4 s away."""
    limits = PlanLimits(max_swing_rad=0.6, max_duration_s=4.0)
    long = plan_polyline(SphereState.at_rest(), [[20.0, 0.0]], PARAMS, limits)
    assert long.n_segments == 1 and long.n_swings >= 5, 'one 20 m segment, several swings'
    t0 = 3 * NS
    sched = TrajectorySchedule([(t0, long)])
    for t_ns in np.linspace(t0, sched.end_ns, 97).astype(np.int64):
        cut = sched.cut_time_ns(int(t_ns))
        assert t_ns <= cut <= t_ns + 4 * NS, (
            f'at {t_ns} the next rest point is {(cut - t_ns) / NS:.2f} s ahead: a new plan '
            'would wait longer than one swing')
        at = sched.sample_at(cut)
        assert np.linalg.norm(at.omega) < 1e-9, 'the cut is a rest point: the shell is still'
    # without the swing limit the same segment is one swing: nothing to cut at inside it
    single = plan_polyline(SphereState.at_rest(), [[20.0, 0.0]], PARAMS,
                           PlanLimits(max_swing_rad=0.6))
    lone = TrajectorySchedule([(t0, single)])
    assert lone.cut_time_ns(t0 + 1) - t0 > 10 * NS


def test_a_delayed_schedule_is_the_same_plan_later(plans):
    first, second = plans
    sched = TrajectorySchedule()
    sched.replace_after(0, 2 * NS, first)
    sched.replace_after(sched.end_ns, sched.end_ns, second)
    late = sched.delayed(NS // 2)
    assert late.end_ns == sched.end_ns + NS // 2
    np.testing.assert_array_equal(late.rest_points_ns(), sched.rest_points_ns() + NS // 2)
    t = 3 * NS
    np.testing.assert_array_equal(late.sample_at(t + NS // 2).position,
                                  sched.sample_at(t).position)
    assert sched.end_ns == 2 * NS + round(first.duration * NS) + round(second.duration * NS), \
        'the original is unchanged'


def test_the_piece_running_at_a_time(plans):
    first, second = plans
    t0 = 5 * NS
    t1 = t0 + round(first.duration * NS)
    sched = TrajectorySchedule([(t0, first), (t1, second)])
    assert sched.piece_at(t0 - NS) == (t0, first), 'before the start: the first piece'
    assert sched.piece_at(t1 - 1) == (t0, first)
    assert sched.piece_at(t1) == (t1, second), 'a piece runs from its start'
    assert sched.piece_at(sched.end_ns + NS) == (t1, second)
