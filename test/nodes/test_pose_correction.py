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

"""
nodes.pose_correction: the attitude check at the end of a pose goal's plan, without ROS.

``PoseCorrection`` is a mixin of path_input; here it runs on a small host that has the
attributes the mixin uses (a real ``core.goals.GoalBook`` and real parameters, recording
stand-ins for the publishers, the logger, the state request and the settle timer), so every
verdict of :meth:`_check_pose` is checked directly: SUCCEEDED within the tolerance, a
corrective contact path from the measured rest state above it, ABORTED when the corrections
are used up, diverge or cannot be planned; how a track ends (:meth:`_end_track`,
:meth:`_finish`), the settle timer, and the diagnostic values of :meth:`_pose_values`.
"""

import math
from types import SimpleNamespace

import numpy as np
import pytest
from ros_sphere_robot.adapters.paths import path_to_poses, stamp_to_ns, StampedPoses
from ros_sphere_robot.core.errors import ConvergenceError, UnreachableError
from ros_sphere_robot.core.goals import EVENT_STATUS, format_goal_id, GoalBook, GoalEvent
from ros_sphere_robot.core.kinematics import orientation_error
from ros_sphere_robot.core.model import SphereParams, SphereState
from ros_sphere_robot.core.orientation import plan_to_pose, roll_polyline
from ros_sphere_robot.nodes.diagnostics import OK, WARN
from ros_sphere_robot.nodes.pose_correction import PoseCorrection, PoseTrack
from ros_sphere_robot.params.path_input import PathInputParams, PoseCorrectionParams

from .common import RecordingLogger

R = SphereParams().shell_radius
GOAL_XY = (0.3, 0.2)


def _yaw(angle):
    """Quaternion (x, y, z, w) of a rotation by ``angle`` about the vertical."""
    return np.array([0.0, 0.0, math.sin(angle / 2.0), math.cos(angle / 2.0)])


GOAL_Q = _yaw(math.pi / 2)


class _Calls:
    """Stand-in for a publisher, timer or state request: records what it is asked."""

    def __init__(self):
        self.published, self.cancels, self.requests = [], 0, []

    def publish(self, msg=None):
        self.published.append(msg)

    def cancel(self):
        self.cancels += 1

    def request(self, now_ns):
        self.requests.append(now_ns)


class Host(PoseCorrection):
    """What PathInputNode gives the mixin, with recorders instead of ROS."""

    def __init__(self, tolerance=0.035, max_corrections=3, solve=None, now_ns=10_000):
        self._correction = SimpleNamespace(value=PoseCorrectionParams(
            orientation_tolerance_rad=tolerance, max_corrections=max_corrections))
        self._cfg = SimpleNamespace(value=PathInputParams())
        self._goals = GoalBook(20)
        self._attempts = {}
        self._counts = {'corrections_published': 0}
        self._pub, self._diag = _Calls(), _Calls()
        self._state, self._settle_timer = _Calls(), _Calls()
        self._status = None
        self._last_goal = None
        self._last_vertices = None
        self._track = self._checked = self._pending = None
        self.logger = RecordingLogger()
        self.events, self.solves, self.goal_status_published = [], [], 0
        self.now_ns = now_ns
        self._solve = solve

    def get_logger(self):
        return self.logger

    def _now_ns(self):
        return self.now_ns

    def _event(self, record, event, reason=''):
        self.events.append((record, event, reason))

    def _publish_goal_status(self):
        self.goal_status_published += 1

    def _solve_pose(self, start, goal_xy, goal_quaternion):
        self.solves.append((start, np.array(goal_xy), np.array(goal_quaternion)))
        if self._solve is not None:
            return self._solve(start, goal_xy, goal_quaternion)
        # a two-segment polyline from the start to the goal position
        mid = (start.position + np.asarray(goal_xy)) / 2.0 + (0.0, 0.05)
        return np.array([start.position, mid, goal_xy])

    def status_of(self, track):
        return self._goals.get(track.goal_id).status


def _pose_goal(host, xy=GOAL_XY, quat=GOAL_Q, stamp_ns=1_000):
    """Accept a pose goal, make it executing and put its track in progress on the host."""
    record = host._goals.add(stamp_ns)
    host._goals.apply(record.goal_id, GoalEvent.EXECUTING, 'plan')
    track = PoseTrack(record.goal_id, np.array(xy, dtype=float), np.array(quat, dtype=float))
    host._track = track
    return track


def _odom(xy, quat, stamp_ns=0):
    return StampedPoses(frame_id='odom', stamp_ns=stamp_ns, positions=[[xy[0], xy[1], R]],
                        quaternions=[quat])


def _plan_ended(host, track, xy, quat):
    """Check the end as the node does once the plan ran out and the settled state is in."""
    track.checking = False
    host._check_pose(track, _odom(xy, quat))


def test_a_new_pose_track_is_a_plan_running_with_nothing_checked_and_its_own_lists():
    a = PoseTrack(b'\x03' * 16, np.array(GOAL_XY), GOAL_Q)
    b = PoseTrack(b'\x04' * 16, np.array(GOAL_XY), GOAL_Q)
    assert a.taken is True and a.checking is False and a.check_since_ns == 0
    assert a.stamps_ns == [] and a.attitude_errors == [] and a.outcome == ''
    a.stamps_ns.append(1)
    a.attitude_errors.append(0.1)
    assert b.stamps_ns == [] and b.attitude_errors == [], 'no list shared between tracks'


# --- the verdict of one check ---------------------------------------------------------------

def test_an_attitude_within_tolerance_ends_the_goal_succeeded_and_reports_both_errors():
    host = Host()
    track = _pose_goal(host)
    _plan_ended(host, track, (0.303, 0.2), _yaw(math.pi / 2 + 0.02))
    assert host.status_of(track) == EVENT_STATUS[GoalEvent.SUCCEEDED]
    assert track.attitude_errors == [pytest.approx(0.02, abs=1e-12)], (
        'a yaw 0.02 rad off is an attitude error of 0.02 rad')
    assert track.position_errors == [pytest.approx(0.003, abs=1e-12)]
    [(record, event, reason)] = host.events
    assert event is GoalEvent.SUCCEEDED and record.goal_id == track.goal_id
    assert reason == 'attitude error 0.0200 rad, position error 3.0 mm after 0 correction(s)'
    assert host._last_goal == record and record.reason == reason
    assert host.solves == [] and host._pub.published == [], 'nothing to correct'
    assert host._status.level == OK and host._status.message == f'pose goal: {reason}'
    assert host._diag.published and host.goal_status_published >= 1
    assert host._track is None and host._checked is track
    assert track.outcome == f'succeeded: {reason}'
    level, text = host.logger.lines[-1]
    assert level == 'info' and text.startswith(f'goal {format_goal_id(track.goal_id)} reached')


def test_an_attitude_error_exactly_at_the_tolerance_succeeds():
    measured = _yaw(math.pi / 2 + 0.05)
    host = Host(tolerance=orientation_error(measured, GOAL_Q))
    track = _pose_goal(host)
    _plan_ended(host, track, GOAL_XY, measured)
    assert host.status_of(track) == EVENT_STATUS[GoalEvent.SUCCEEDED], 'within means <='
    assert host.solves == []


def test_the_attitude_is_judged_as_a_rotation_whatever_the_quaternions_sign_and_scale():
    host = Host(tolerance=1e-6)
    track = _pose_goal(host)
    _plan_ended(host, track, GOAL_XY, -1.005 * GOAL_Q)   # the same rotation, tf2's 1 % off unit
    assert host.status_of(track) == EVENT_STATUS[GoalEvent.SUCCEEDED]
    assert track.attitude_errors[0] < 1e-12


def test_a_position_miss_alone_does_not_fail_a_pose_goal_it_is_reported():
    host = Host()
    track = _pose_goal(host)
    _plan_ended(host, track, (0.3, 0.4), GOAL_Q)          # 0.2 m off, attitude exact
    assert host.status_of(track) == EVENT_STATUS[GoalEvent.SUCCEEDED]
    assert track.position_errors == [pytest.approx(0.2)]
    assert 'position error 200.0 mm' in host.events[0][2]


def test_an_attitude_above_tolerance_publishes_a_correction_solved_from_the_measured_rest_state():
    host = Host()
    track = _pose_goal(host)
    measured_xy, measured_q = (0.304, 0.198), _yaw(math.pi / 2 + 0.15)
    _plan_ended(host, track, measured_xy, measured_q)
    [(start, goal_xy, goal_q)] = host.solves
    rest = SphereState.at_rest(*measured_xy, measured_q)
    np.testing.assert_allclose(start.position, measured_xy, atol=0.0)
    np.testing.assert_allclose(start.quaternion, measured_q, atol=1e-15)
    np.testing.assert_allclose(start.q, rest.q, atol=0.0, err_msg='pendulum hanging')
    assert not np.any(start.omega) and not np.any(start.q_dot), 'from rest'
    np.testing.assert_array_equal(goal_xy, GOAL_XY)
    np.testing.assert_array_equal(goal_q, GOAL_Q)
    # the contact path: the solved polyline, the node's frame, its own stamp
    [path] = host._pub.published
    got = path_to_poses(path)
    assert got.frame_id == 'odom' and len(got) == 3
    np.testing.assert_allclose(got.xy, host._last_vertices, atol=0.0)
    np.testing.assert_allclose(got.xy[0], measured_xy, atol=0.0)
    assert track.stamps_ns == [stamp_to_ns(path.header.stamp)]
    assert host._attempts[track.goal_id] is track.stamps_ns, 'listed on goal_status'
    assert track.taken is False, 'ACCEPTED until the generator takes it'
    assert host._counts['corrections_published'] == 1
    # the goal is not over: still executing, no event, the track still in progress
    assert host.status_of(track) == EVENT_STATUS[GoalEvent.EXECUTING]
    assert host.events == [] and host._track is track and host._checked is None
    assert track.attitude_errors == [pytest.approx(0.15, abs=1e-12)]
    assert host._status.level == OK and 'correction 1 of 3' in host._status.message
    assert '0.1500 rad > 0.035 rad' in host._status.message
    assert host._diag.published and host.goal_status_published == 1


def test_a_corrections_stamp_is_newer_than_every_goal_and_correction_even_on_a_still_clock():
    host = Host(now_ns=5)                       # the clock is behind every stamp
    other = host._goals.add(1_000)
    host._attempts[other.goal_id] = [9_000]      # another goal's correction
    track = _pose_goal(host, stamp_ns=2_000)
    off = _yaw(math.pi / 2 + 0.2)
    _plan_ended(host, track, GOAL_XY, off)
    assert track.stamps_ns == [9_001], 'one past the newest stamp: it names one contact path'
    _plan_ended(host, track, GOAL_XY, off)
    assert track.stamps_ns == [9_001, 9_002]
    host.now_ns = 10 ** 12                        # a clock ahead of them all: its time
    _plan_ended(host, track, GOAL_XY, off)
    assert track.stamps_ns == [9_001, 9_002, 10 ** 12]
    stamps = [stamp_to_ns(p.header.stamp) for p in host._pub.published]
    assert stamps == track.stamps_ns


def test_corrections_stop_at_max_corrections_with_a_warn_and_the_goal_aborted():
    host = Host(max_corrections=2)
    track = _pose_goal(host)
    for off in (0.10, 0.09, 0.08):
        _plan_ended(host, track, GOAL_XY, _yaw(math.pi / 2 + off))
    assert len(host.solves) == 2 and len(host._pub.published) == 2
    assert host.status_of(track) == EVENT_STATUS[GoalEvent.ABORTED]
    [(_, event, reason)] = host.events
    assert event is GoalEvent.ABORTED
    assert reason == 'orientation tolerance not reached: 0.0800 rad after 2 corrections'
    assert host._status.level == WARN
    assert 'max_corrections = 2' in host._status.message
    assert 'orientation_tolerance_rad = 0.035' in host._status.message
    assert host.logger.lines[-1][0] == 'warning'
    assert host._track is None and track.outcome == f'aborted: {reason}'
    assert track.attitude_errors == pytest.approx([0.10, 0.09, 0.08], abs=1e-12)


def test_max_corrections_zero_checks_only_and_never_corrects():
    host = Host(max_corrections=0)
    track = _pose_goal(host)
    _plan_ended(host, track, GOAL_XY, _yaw(math.pi / 2 + 0.1))
    assert host.solves == [] and host._pub.published == []
    assert host.status_of(track) == EVENT_STATUS[GoalEvent.ABORTED]
    assert 'after 0 corrections' in host.events[0][2]
    assert 'max_corrections = 0' in host._status.message


def test_a_correction_a_little_worse_is_tried_again_one_over_twice_the_first_error_aborts():
    host = Host(max_corrections=10)
    track = _pose_goal(host)
    _plan_ended(host, track, GOAL_XY, _yaw(math.pi / 2 + 0.10))
    _plan_ended(host, track, GOAL_XY, _yaw(math.pi / 2 + 0.19))   # 1.9 x the first
    assert len(host._pub.published) == 2 and host.events == []
    _plan_ended(host, track, GOAL_XY, _yaw(math.pi / 2 + 0.21))   # 2.1 x the first
    assert len(host._pub.published) == 2, 'no third correction'
    assert host.status_of(track) == EVENT_STATUS[GoalEvent.ABORTED]
    assert host.events[0][2] == ('orientation tolerance not reached: 0.2100 rad after 2 '
                                 'corrections')
    assert 'corrections diverging: 0.1000 -> 0.2100 rad, over 2 times the first' in (
        host._status.message)
    assert host._status.level == WARN


def test_divergence_is_measured_against_the_first_check_not_the_previous_one():
    host = Host(max_corrections=10)
    track = _pose_goal(host)
    for off in (0.10, 0.15):
        _plan_ended(host, track, GOAL_XY, _yaw(math.pi / 2 + off))
    _plan_ended(host, track, GOAL_XY, _yaw(math.pi / 2 + 0.25))   # < 2 x 0.15, > 2 x 0.10
    assert host.status_of(track) == EVENT_STATUS[GoalEvent.ABORTED]
    assert 'diverging: 0.1000 -> 0.2500' in host._status.message


@pytest.mark.parametrize('error', [UnreachableError('no polyline within max_length_m'),
                                   ConvergenceError('no polyline within max_length_m'),
                                   ValueError('no polyline within max_length_m')])
def test_a_corrective_plan_that_cannot_be_made_aborts_the_goal_with_the_solvers_reason(error):
    def fail(*_args):
        raise error
    host = Host(solve=fail)
    track = _pose_goal(host)
    _plan_ended(host, track, GOAL_XY, _yaw(math.pi / 2 + 0.1))
    assert host._pub.published == [] and track.stamps_ns == []
    assert host._counts['corrections_published'] == 0
    assert host.status_of(track) == EVENT_STATUS[GoalEvent.ABORTED]
    assert host.events[0][2] == ('orientation tolerance not reached: 0.1000 rad after 0 '
                                 'corrections (corrective plan 1 failed: no polyline within '
                                 'max_length_m)')
    assert host._status.level == WARN and host._track is None


@pytest.mark.parametrize('xy, quat, what', [
    (GOAL_XY, (math.nan, 0.0, 0.0, 1.0), 'quaternion must be 4 finite numbers'),
    (GOAL_XY, (0.0, 0.0, 0.0, 0.0), 'got norm 0'),        # would have an attitude error of 0
    (GOAL_XY, 2.0 * GOAL_Q, 'got norm 2'),
    ((math.nan, 0.2), GOAL_Q, 'position must be finite'),  # would have no miss at all
])
def test_a_malformed_measured_state_aborts_the_goal_with_its_reason_and_corrects_nothing(
        xy, quat, what):
    host = Host(tolerance=math.pi)                       # any real attitude would pass
    track = _pose_goal(host)
    _plan_ended(host, track, xy, np.array(quat, dtype=float))
    assert host.status_of(track) == EVENT_STATUS[GoalEvent.ABORTED]
    [(_, event, reason)] = host.events
    assert event is GoalEvent.ABORTED and reason.startswith(
        'measured state not usable to check the pose: ') and what in reason
    assert host.solves == [] and host._pub.published == [] and track.attitude_errors == []
    assert host._status.level == WARN and host._track is None
    level, text = host.logger.lines[-1]
    assert level == 'warning' and text.endswith(reason)


def test_a_measured_attitude_at_the_gimbal_singularity_aborts_instead_of_raising():
    """Rolled a quarter turn about x: q2 = -pi/2, no rest state to plan a correction from."""
    host = Host()
    track = _pose_goal(host)
    half = math.sqrt(0.5)
    _plan_ended(host, track, GOAL_XY, np.array([half, 0.0, 0.0, half]))
    assert host.status_of(track) == EVENT_STATUS[GoalEvent.ABORTED]
    [(_, _, reason)] = host.events
    assert 'corrective plan 1 failed' in reason and 'singularity' in reason
    assert host.solves == [] and host._pub.published == []


def test_the_pose_solver_s_correction_rolls_the_measured_attitude_onto_the_goal():
    def solve(start, goal_xy, goal_quaternion):
        return plan_to_pose(start, goal_xy, goal_quaternion).vertices
    host = Host(solve=solve)
    track = _pose_goal(host)
    measured_xy, measured_q = (0.304, 0.2), _yaw(math.pi / 2 + 0.15)
    _plan_ended(host, track, measured_xy, measured_q)
    [path] = host._pub.published
    xy = path_to_poses(path).xy
    np.testing.assert_allclose(xy[0], measured_xy, atol=1e-9)
    np.testing.assert_allclose(xy[-1], GOAL_XY, atol=1e-6)
    end_q = roll_polyline(measured_q, xy, R)[-1]
    assert orientation_error(end_q, GOAL_Q) < 1e-6, (
        'rolled from the measured attitude (holonomy), the polyline ends at the goal attitude')


# --- how a track ends -------------------------------------------------------------------------

def test_finishing_a_goal_that_has_ended_already_ends_the_track_without_an_event():
    host = Host()
    track = _pose_goal(host)
    host._goals.apply(track.goal_id, GoalEvent.CANCELED, 'stop service')
    _plan_ended(host, track, GOAL_XY, GOAL_Q)
    assert host.events == [] and host._last_goal is None, 'an ended goal stays ended'
    assert host.status_of(track) == EVENT_STATUS[GoalEvent.CANCELED]
    assert host._track is None and host._checked is track
    assert track.outcome.startswith('succeeded: ') and host._status.level == OK


def test_finishing_a_goal_the_book_has_forgotten_ends_the_track_without_an_event():
    host = Host()
    track = PoseTrack(b'\x01' * 16, np.array(GOAL_XY), GOAL_Q)
    host._track = track
    host._correction = SimpleNamespace(value=PoseCorrectionParams(max_corrections=0))
    _plan_ended(host, track, GOAL_XY, _yaw(math.pi / 2 + 0.1))
    assert host.events == [] and host._last_goal is None
    assert host._track is None and track.outcome.startswith('aborted: ')
    assert host._status.level == WARN and host.goal_status_published == 1


def test_ending_a_track_while_its_end_is_checked_cancels_the_state_request_and_settle_timer():
    host = Host()
    track = _pose_goal(host)
    track.checking = True
    host._end_track('superseded: by another goal')
    assert host._state.cancels == 1 and host._settle_timer.cancels == 1
    assert host._track is None and host._checked is track
    assert track.outcome == 'superseded: by another goal'


def test_ending_a_track_while_a_new_goal_waits_for_the_state_keeps_the_request():
    host = Host()
    track = _pose_goal(host)
    track.checking = True
    host._pending = ('goal_path', lambda odom: None)   # the request now serves that goal
    host._end_track('superseded: by another goal')
    assert host._state.cancels == 0 and host._settle_timer.cancels == 0
    assert host._track is None and host._checked is track


def test_ending_a_track_whose_plan_still_runs_cancels_nothing():
    host = Host()
    track = _pose_goal(host)
    host._end_track('canceled: stop service')
    assert host._state.cancels == 0 and host._settle_timer.cancels == 0
    assert host._checked is track and track.outcome == 'canceled: stop service'


def test_ending_without_a_track_changes_nothing():
    host = Host()
    earlier = PoseTrack(b'\x02' * 16, np.array(GOAL_XY), GOAL_Q, outcome='succeeded: ok')
    host._checked = earlier
    host._end_track('aborted: whatever')
    assert host._checked is earlier and earlier.outcome == 'succeeded: ok'
    assert host._state.cancels == 0 and host._settle_timer.cancels == 0


# --- the settle timer -------------------------------------------------------------------------

def test_the_settle_timer_asks_for_the_state_again_while_the_end_is_checked():
    host = Host(now_ns=123_456)
    track = _pose_goal(host)
    track.checking = True
    host._on_settle_timer()
    assert host._settle_timer.cancels == 1, 'one shot: the next state re-arms it if needed'
    assert host._state.requests == [123_456]


@pytest.mark.parametrize('case', ['no track', 'plan running', 'a goal waits for the state'])
def test_the_settle_timer_asks_for_nothing_unless_the_end_is_checked(case):
    host = Host()
    if case != 'no track':
        track = _pose_goal(host)
        track.checking = case == 'a goal waits for the state'
        if track.checking:
            host._pending = ('goal_pose', lambda odom: None)
    host._on_settle_timer()
    assert host._settle_timer.cancels == 1 and host._state.requests == []


# --- diagnostics ------------------------------------------------------------------------------

def test_pose_values_are_empty_before_any_pose_goal():
    assert Host()._pose_values() == {
        'pose_check': '', 'pose_corrections': 0, 'pose_attitude_errors_rad': '',
        'pose_position_errors_m': '', 'pose_final_attitude_error_rad': '',
        'pose_final_position_error_m': ''}


def test_pose_values_follow_a_goal_through_its_plan_check_correction_and_end():
    host = Host()
    track = _pose_goal(host)
    assert host._pose_values()['pose_check'] == 'plan running'
    track.checking = True
    assert host._pose_values()['pose_check'] == 'checking the end'
    _plan_ended(host, track, (0.3, 0.21), _yaw(math.pi / 2 + 0.15))
    values = host._pose_values()
    assert values['pose_check'] == 'correction 1 running' and values['pose_corrections'] == 1
    assert values['pose_attitude_errors_rad'] == '0.15000'
    assert values['pose_position_errors_m'] == '0.01000'
    assert values['pose_final_attitude_error_rad'] == '', 'not final while it runs'
    assert values['pose_final_position_error_m'] == ''
    _plan_ended(host, track, (0.3, 0.202), _yaw(math.pi / 2 + 0.01))
    values = host._pose_values()
    assert values['pose_check'] == track.outcome and values['pose_check'].startswith(
        'succeeded: attitude error 0.0100 rad, position error 2.0 mm after 1 correction(s)')
    assert values['pose_corrections'] == 1
    assert values['pose_attitude_errors_rad'] == '0.15000, 0.01000'
    assert values['pose_position_errors_m'] == '0.01000, 0.00200'
    assert values['pose_final_attitude_error_rad'] == '0.01000'
    assert values['pose_final_position_error_m'] == '0.00200'


def test_pose_values_of_a_goal_ended_before_any_check_have_no_final_errors():
    host = Host()
    _pose_goal(host)
    host._end_track('superseded: by a newer goal')
    values = host._pose_values()
    assert values['pose_check'] == 'superseded: by a newer goal'
    assert values['pose_attitude_errors_rad'] == ''
    assert values['pose_final_attitude_error_rad'] == ''
    assert values['pose_corrections'] == 0
