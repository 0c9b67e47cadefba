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
path_input node in-process: goals become contact paths; every bad input is refused clearly.

Each case checks the three promises of issue 6: one clear log line (the diagnostic carries the
same text), an ERROR diagnostic naming the problem, and the last good contact path kept.
"""

import math
from pathlib import Path as FsPath
import time

from action_msgs.msg import GoalStatus, GoalStatusArray
from diagnostic_msgs.msg import DiagnosticArray
from geometry_msgs.msg import PoseStamped
from nav_msgs.msg import Odometry, Path
import numpy as np
import pytest
from rclpy.executors import SingleThreadedExecutor
from rclpy.node import Node
from rclpy.parameter import Parameter

from ros_sphere_robot.adapters.diagnostics import ERROR, OK, values_from_status, WARN
from ros_sphere_robot.adapters.goal_status import status_array_to_records
from ros_sphere_robot.adapters.paths import path_to_poses, stamp_to_ns, xy_to_path
from ros_sphere_robot.adapters.qos import (GOAL_EVENTS_QOS, GOAL_STATUS_QOS, INPUT_QOS,
                                           LATCHED_QOS, RECEIVED_GOALS_QOS, STATE_QOS)
from ros_sphere_robot.core.goals import format_event, GoalEvent, parse_event
from ros_sphere_robot.core.orientation import orientation_error, roll_polyline
from ros_sphere_robot.core.paths import path_length
from ros_sphere_robot.nodes import path_input_node as pin
from ros_sphere_robot.nodes.path_input_node import PathInputNode

from std_msgs.msg import String

pytestmark = pytest.mark.ros
CONFIG = FsPath(__file__).resolve().parents[2] / 'config' / 'path_input.yaml'


class Rig:
    """A path_input node plus a peer node that plays odometry and goals and listens."""

    def __init__(self, ctx, overrides=(), cli_args=None, namespace='/pi_test'):
        # The pose solver's wall-time budget is a backstop for a starved machine (the
        # deterministic budget is pose_goal.max_evaluations): loaded, 2 s were used up by one
        # correction. Tests not about it get a patient one; the budget test sets its own.
        overrides = list(overrides)
        if not any(p.name == 'pose_solve_budget_s' for p in overrides):
            overrides.append(Parameter('pose_solve_budget_s', value=600.0))
        self.node = PathInputNode(context=ctx, namespace=namespace,
                                  parameter_overrides=overrides, cli_args=cli_args)
        self.peer = Node('peer', context=ctx, namespace=namespace)
        self.executor = SingleThreadedExecutor(context=ctx)
        self.executor.add_node(self.node)
        self.executor.add_node(self.peer)
        self.paths, self.diags = [], []
        self.peer.create_subscription(Path, 'contact_path', self.paths.append, LATCHED_QOS)
        self.peer.create_subscription(DiagnosticArray, 'diagnostics', self._on_diag, 10)
        self.odom_pub = self.peer.create_publisher(Odometry, 'odom', STATE_QOS)
        self.goal_status, self.events = [], []
        self.peer.create_subscription(GoalStatusArray, 'goal_status', self.goal_status.append,
                                      GOAL_STATUS_QOS)
        self.peer.create_subscription(String, 'goal_events',
                                      lambda m: self.events.append(m.data), GOAL_EVENTS_QOS)
        self.event_pub = self.peer.create_publisher(String, 'goal_events', GOAL_EVENTS_QOS)
        self.path_pub = self.peer.create_publisher(Path, 'goal_path', INPUT_QOS)
        self.pose_pub = self.peer.create_publisher(PoseStamped, 'goal_pose', INPUT_QOS)
        self._odom_timer = None

    def _on_diag(self, msg):
        self.diags.extend(msg.status)

    def spin_until(self, cond, timeout=60.0):
        end = time.monotonic() + timeout
        while time.monotonic() < end:
            self.executor.spin_once(timeout_sec=0.02)
            if cond():
                return True
        return False

    def odom(self, x=0.0, y=0.0, quat=(0.0, 0.0, 0.0, 1.0), vx=0.0):
        """Play a robot at (x, y), at rest or rolling at vx: odometry every 20 ms."""
        self._pose = (x, y, quat)
        self._vx = vx
        if self._odom_timer is None:
            self._odom_timer = self.peer.create_timer(0.02, self._publish_odom)
        self._publish_odom()

    def _publish_odom(self):
        x, y, quat = self._pose
        msg = Odometry()
        msg.header.frame_id = 'odom'
        msg.header.stamp = self.node.get_clock().now().to_msg()
        msg.pose.pose.position.x, msg.pose.pose.position.y = x, y
        o = msg.pose.pose.orientation
        o.x, o.y, o.z, o.w = quat
        msg.twist.twist.linear.x = getattr(self, '_vx', 0.0)
        self.odom_pub.publish(msg)

    def send_path(self, points, frame='odom'):
        pts = np.asarray(points, dtype=float).reshape(-1, 2)
        return self._send(self.path_pub, xy_to_path(pts, frame, 0))

    def send_pose(self, xy, quat, frame='odom', stamp_ns=0):
        msg = PoseStamped()
        msg.header.frame_id = frame
        msg.header.stamp.sec, msg.header.stamp.nanosec = divmod(stamp_ns, 1_000_000_000)
        msg.pose.position.x, msg.pose.position.y = xy
        o = msg.pose.orientation
        o.x, o.y, o.z, o.w = quat
        return self._send(self.pose_pub, msg)

    def _send(self, pub, msg):
        n_diag, n_paths = len(self.diags), len(self.paths)
        assert self.spin_until(lambda: pub.get_subscription_count() > 0, 60.0), \
            'the node subscribes to its input'
        pub.publish(msg)
        assert self.spin_until(lambda: any(d.message and 'waiting' not in d.message
                                           for d in self.diags[n_diag:]), 10.0), \
            'every goal must be answered by a diagnostic at once'
        self.spin_until(lambda: len(self.paths) > n_paths, 0.3)
        status = [d for d in self.diags[n_diag:] if d.values][-1]
        return status, self.paths[n_paths:]

    def close(self):
        self.executor.shutdown()
        self.peer.destroy_node()
        self.node.destroy_node()


@pytest.fixture
def rig(ros_context):
    r = Rig(ros_context)
    r.odom()
    yield r
    r.close()


def _level(status):
    return int.from_bytes(status.level, 'little')


def test_path_becomes_contact_path_from_the_robot(rig):
    rig.odom(0.2, 0.1)
    status, paths = rig.send_path([[0.2, 0.1], [1.0, 0.1], [1.0, 0.8]])
    assert _level(status) == OK, status.message
    assert len(paths) == 1, 'one contact path per accepted goal'
    got = path_to_poses(paths[0])
    np.testing.assert_allclose(got.xy, [[0.2, 0.1], [1.0, 0.1], [1.0, 0.8]], atol=1e-12,
                               err_msg='the contact path starts at the robot and keeps corners')
    assert got.frame_id == 'odom' and np.all(got.positions[:, 2] == 0.0)
    assert values_from_status(status)['contact_path_vertices'] == '3'


def _assert_refused(rig, status, paths, *words):
    assert _level(status) == ERROR, f'expected an ERROR diagnostic, got {status.message!r}'
    for w in words:
        assert w in status.message, f'the diagnostic must name the problem ({w!r}): ' \
            f'{status.message!r}'
    assert not paths, 'a refused goal must not publish a contact path'
    assert rig.node._last_vertices is not None, 'the last good contact path is kept'


@pytest.mark.parametrize('points, words', [
    ([], ('empty',)),
    ([[1.0, 1.0]], ('single pose',)),
    ([[0.0, 0.0], [math.nan, 1.0]], ('not finite',)),
    ([[0.0, 0.0], [1.0, math.inf]], ('not finite',)),
    ([[0.0, 0.0], [1e6, 0.0]], ('max_coordinate_m',)),
    ([[0.5, 0.5], [0.5, 0.5], [0.5, 0.5]], ('coincide',)),
])
def test_bad_paths_are_refused_and_the_last_good_path_kept(rig, points, words):
    status, paths = rig.send_path([[0.0, 0.0], [0.5, 0.0]])
    assert _level(status) == OK and paths
    good = rig.paths[-1]
    status, paths = rig.send_path(points)
    _assert_refused(rig, status, paths, *words)
    assert rig.paths[-1] is good
    assert rig.node.count_subscribers('contact_path') >= 1


def test_wrong_frame_is_refused(rig):
    rig.send_path([[0.0, 0.0], [0.5, 0.0]])
    status, paths = rig.send_path([[0.0, 0.0], [0.5, 0.5]], frame='map')
    _assert_refused(rig, status, paths, "'map'", "'odom'")


def test_too_many_poses_is_refused(ros_context):
    r = Rig(ros_context, overrides=[Parameter('limits.max_poses', value=10)])
    try:
        r.odom()
        r.send_path([[0.0, 0.0], [0.5, 0.0]])
        status, paths = r.send_path(np.column_stack([np.linspace(0, 1, 11), np.zeros(11)]))
        _assert_refused(r, status, paths, '11 poses', 'max_poses = 10')
    finally:
        r.close()


def test_duplicates_and_zero_length_segments_warn_and_use_the_cleaned_path(rig):
    status, paths = rig.send_path([[0.0, 0.0], [0.5, 0.0], [0.5, 0.0], [0.5, 0.0],
                                   [0.5, 0.5], [0.5, 0.5]])
    assert _level(status) == WARN, 'removed duplicates are worth one warning'
    assert 'duplicate' in status.message
    np.testing.assert_allclose(path_to_poses(paths[0]).xy, [[0, 0], [0.5, 0], [0.5, 0.5]])


def test_goal_pose_gives_a_polyline_that_rolls_to_the_orientation(rig):
    # A quarter turn about the vertical: only reachable by rolling a loop (holonomy).
    goal_q = (0.0, 0.0, math.sin(math.pi / 8), math.cos(math.pi / 8))
    status, paths = rig.send_pose((0.3, 0.2), goal_q)
    assert _level(status) == OK, status.message
    xy = path_to_poses(paths[0]).xy
    np.testing.assert_allclose(xy[0], [0, 0], atol=1e-12)
    np.testing.assert_allclose(xy[-1], [0.3, 0.2], atol=1e-6)
    rolled = roll_polyline([0, 0, 0, 1.0], xy, 0.1)[-1]
    assert orientation_error(rolled, goal_q) < 1e-6, \
        'rolling the published polyline without slip or spin must reach the goal orientation'


def test_a_goal_pose_while_moving_rolls_to_its_position_then_corrects_from_rest(rig):
    """
    A polyline solved from a passing state turns the shell by the wrong holonomy.

    The generator plans on from the end of the current segment, not from where the goal
    found the robot: the goal pose is rolled to its position first (a straight contact
    path), and its attitude is checked and corrected at rest like any pose goal's.
    """
    rig.odom(0.1, 0.0, vx=0.3)
    goal_q = (0.0, 0.0, math.sin(math.pi / 8), math.cos(math.pi / 8))
    status, paths = rig.send_pose((0.5, 0.3), goal_q)
    assert _level(status) == OK, status.message
    np.testing.assert_allclose(path_to_poses(paths[0]).xy, [[0.1, 0.0], [0.5, 0.3]],
                               atol=1e-12)
    assert rig.node._track is not None, 'the attitude is still checked at the end'
    rig.odom(0.0, 0.0)


def test_goal_pose_without_orientation_goes_straight(rig):
    status, paths = rig.send_pose((0.4, -0.3), (0.0, 0.0, 0.0, 0.0))
    assert _level(status) == OK, status.message
    np.testing.assert_allclose(path_to_poses(paths[0]).xy, [[0, 0], [0.4, -0.3]])


@pytest.mark.parametrize('xy, quat, words', [
    ((math.nan, 0.0), (0, 0, 0, 1.0), ('not finite',)),
    ((5e6, 0.0), (0, 0, 0, 1.0), ('max_coordinate_m',)),
    ((0.3, 0.0), (0, 0, 0, 5.0), ('unit quaternion',)),
])
def test_bad_goal_poses_are_refused(rig, xy, quat, words):
    rig.send_path([[0.0, 0.0], [0.5, 0.0]])
    status, paths = rig.send_pose(xy, quat)
    _assert_refused(rig, status, paths, *words)


def test_unreachable_goal_pose_is_refused(ros_context):
    # A half turn about the vertical cannot be rolled within 5 cm of path.
    r = Rig(ros_context, overrides=[Parameter('pose_goal.max_length_m', value=0.05)])
    try:
        r.odom()
        r.send_path([[0.0, 0.0], [0.5, 0.0]])
        status, paths = r.send_pose((0.0, 0.0), (0.0, 0.0, 1.0, 0.0))
        _assert_refused(r, status, paths, 'pose goal')
    finally:
        r.close()


def test_goal_before_odometry_waits_for_it(ros_context):
    r = Rig(ros_context)
    try:
        assert r.spin_until(lambda: r.path_pub.get_subscription_count() > 0, 60.0), \
            'the node subscribes to its input'
        r.path_pub.publish(xy_to_path([[1.0, 0.0], [1.0, 1.0]], 'odom', 0))
        r.spin_until(lambda: r.node._pending is not None, 3.0)
        assert not r.paths, 'without odometry there is no start for the contact path'
        r.odom(0.5, 0.0)
        assert r.spin_until(lambda: r.paths, 60.0), 'the goal is served when odometry arrives'
        np.testing.assert_allclose(path_to_poses(r.paths[0]).xy,
                                   [[0.5, 0.0], [1.0, 0.0], [1.0, 1.0]],
                                   err_msg='the path starts where odometry says the robot is')
    finally:
        r.close()


def test_out_of_range_parameters_at_start_and_at_runtime(ros_context):
    r = Rig(ros_context, overrides=[Parameter('limits.max_poses', value=-3)])
    try:
        assert r.node._limits.value.max_poses == 5000, 'a bad value falls back to the default'
        diag = r.node._diag.publish().status[0]
        assert _level(diag) == ERROR and 'limits.max_poses' in diag.message
        result = r.node.set_parameters([Parameter('limits.max_coordinate_m', value=-1.0)])[0]
        assert not result.successful, 'a negative coordinate bound must be refused'
        assert r.node._limits.value.max_coordinate_m == 1000.0, 'the last good value is kept'
        diag = r.node._diag.publish().status[0]
        assert _level(diag) == ERROR and 'limits.max_coordinate_m' in diag.message
        ok = r.node.set_parameters([Parameter('limits.max_coordinate_m', value=10.0)])[0]
        assert ok.successful and r.node._limits.value.max_coordinate_m == 10.0
        r.odom()
        status, paths = r.send_path([[0.0, 0.0], [20.0, 0.0]])
        _assert_refused_no_last(status, paths, 'max_coordinate_m = 10 m')
    finally:
        r.close()


def _assert_refused_no_last(status, paths, *words):
    assert _level(status) == ERROR and not paths
    for w in words:
        assert w in status.message, status.message


def test_config_file_applies_to_a_namespaced_node(ros_context):
    r = Rig(ros_context, cli_args=['--ros-args', '--params-file', str(CONFIG)],
            namespace='/robot7')
    try:
        assert r.node.get_namespace() == '/robot7'
        assert r.node._cfg.value.odom_timeout_s == 0.5, 'the YAML value must apply'
        assert not r.node.parameter_errors, r.node.parameter_errors
    finally:
        r.close()


def test_a_non_unit_goal_quaternion_is_refused(rig):
    """(0, 0, 0.5, 0.5) is not a rotation (norm 0.71): refused, as docs/operation.md says."""
    rig.send_path([[0.0, 0.0], [0.5, 0.0]])
    status, paths = rig.send_pose((0.3, 0.1), (0.0, 0.0, 0.5, 0.5))
    _assert_refused(rig, status, paths, 'unit quaternion')
    # A quaternion off unit only by a sender's rounding is normalised and accepted.
    status, paths = rig.send_pose((0.3, 0.1), (0.0, 0.0, 0.38268, 0.92388))
    assert _level(status) == OK and len(paths) == 1, status.message


def _goals(rig):
    return status_array_to_records(rig.goal_status[-1]) if rig.goal_status else []


def test_every_goal_gets_an_id_and_a_status_and_the_latest_supersedes(rig):
    rig.odom(0.0, 0.0)
    _, paths = rig.send_path([[0.0, 0.0], [0.5, 0.0]])
    assert rig.spin_until(lambda: len(_goals(rig)) == 1)
    first = _goals(rig)[0]
    assert first.status == GoalStatus.STATUS_ACCEPTED
    assert stamp_to_ns(paths[0].header.stamp) == first.stamp_ns, (
        "the contact path's stamp names its goal (GoalInfo.stamp)")
    rig.send_path([])                                   # refused: an answer with the reason
    rig.send_pose((0.3, 0.2), (0.0, 0.0, 0.0, 0.0))      # accepted: supersedes the first
    assert rig.spin_until(lambda: len(_goals(rig)) == 3)
    old, bad, new = _goals(rig)
    assert old.goal_id == first.goal_id and old.status == GoalStatus.STATUS_CANCELED
    assert bad.status == GoalStatus.STATUS_ABORTED and new.status == GoalStatus.STATUS_ACCEPTED
    assert len({old.goal_id, bad.goal_id, new.goal_id}) == 3
    assert old.stamp_ns < bad.stamp_ns < new.stamp_ns
    assert rig.spin_until(lambda: len(rig.events) >= 4)
    said = [parse_event(e) for e in rig.events]
    assert (bad.goal_id, GoalEvent.REJECTED) in [(g, e) for g, e, _ in said]
    reason = next(r for g, e, r in said if g == bad.goal_id)
    assert 'goal_path: path is empty' in reason, reason
    superseded = [r for g, e, r in said if g == old.goal_id and e is GoalEvent.SUPERSEDED]
    assert superseded and superseded[0].startswith('by '), said


def test_other_nodes_events_drive_the_status_and_ended_goals_stay_ended(rig):
    rig.odom(0.0, 0.0)
    rig.send_path([[0.0, 0.0], [0.5, 0.0]])
    assert rig.spin_until(lambda: len(_goals(rig)) == 1)
    goal = _goals(rig)[0]
    for event in (GoalEvent.EXECUTING, GoalEvent.SUCCEEDED, GoalEvent.ABORTED):
        # what the trajectory generator says; a late abort must not undo the success
        rig.event_pub.publish(String(data=format_event(goal.goal_id, event, 'test')))
        rig.spin_until(lambda: False, 0.3)
    assert rig.spin_until(lambda: _goals(rig)[0].status == GoalStatus.STATUS_SUCCEEDED)
    rig.spin_until(lambda: False, 0.3)
    assert _goals(rig)[0].status == GoalStatus.STATUS_SUCCEEDED
    assert rig.node._collect().values['last_goal_status'] == 'succeeded'


QUARTER_TURN = (0.0, 0.0, math.sin(math.pi / 4), math.cos(math.pi / 4))


def _pose_msg(xy, quat):
    msg = PoseStamped()
    msg.header.frame_id = 'odom'
    msg.pose.position.x, msg.pose.position.y = xy
    o = msg.pose.orientation
    o.x, o.y, o.z, o.w = quat
    return msg


def _reasons(rig):
    return {g: (e, r) for g, e, r in (parse_event(x) for x in rig.events)}


def test_a_goal_pose_500_m_away_is_refused_before_any_work(rig):
    """The campaign's 44 s case: farther than pose_goal.max_length_m, refused at once."""
    status, paths = rig.send_pose((500.0, 0.0), QUARTER_TURN)
    _assert_refused_no_last(status, paths, 'goal_pose rejected', '500 m away',
                            'max_length_m = 100 m')
    assert values_from_status(status)['pose_solve_evaluations'] == '0', (
        'no residual evaluation was spent on it')
    assert rig.spin_until(lambda: _goals(rig) and _goals(rig)[-1].status
                          == GoalStatus.STATUS_ABORTED)


def test_an_absurd_goal_pose_ends_within_its_budget_and_the_goal_sent_meanwhile_is_served(
        ros_context, monkeypatch):
    """
    An absurd goal pose is rejected within its budget; the goal sent meanwhile is served.

    99 m away with a quarter turn: every polyline found is longer than 100 m, which takes
    about 50000 residual evaluations to find out. Within pose_goal.max_evaluations = 10000 it
    is rejected with that reason; a goal sent while it was being solved is served next.
    """
    r = Rig(ros_context)
    try:
        r.odom(0.0, 0.0)
        assert r.spin_until(lambda: r.pose_pub.get_subscription_count() > 0, 60.0), \
            'the node subscribes to its input'
        sent = []

        def clock():
            # The first look is the solve of the absurd goal starting: send the next goal now,
            # while this node's executor is busy with the absurd one. The clock stands still:
            # the count of evaluations decides, not the load of the machine.
            if not sent:
                sent.append(1)
                r.pose_pub.publish(_pose_msg((0.3, 0.2), QUARTER_TURN))
            return 0.0

        monkeypatch.setattr(pin, '_wall_s', clock)
        r.pose_pub.publish(_pose_msg((99.0, 0.0), QUARTER_TURN))
        assert r.spin_until(lambda: len(_goals(r)) == 2, 60.0), 'both goals get an answer'
        absurd, normal = _goals(r)
        assert absurd.status == GoalStatus.STATUS_ABORTED
        assert normal.status == GoalStatus.STATUS_ACCEPTED, 'the goal sent meanwhile is served'
        assert r.spin_until(lambda: len(r.paths) == 1, 60.0)
        assert stamp_to_ns(r.paths[0].header.stamp) == normal.stamp_ns
        np.testing.assert_allclose(path_to_poses(r.paths[0]).xy[-1], [0.3, 0.2], atol=1e-6)
        assert r.spin_until(lambda: absurd.goal_id in _reasons(r))
        event, reason = _reasons(r)[absurd.goal_id]
        assert event is GoalEvent.REJECTED
        assert 'goal_pose: pose goal' in reason and 'max_evaluations used up after 10000 ' \
            'residual evaluations (max_evaluations = 10000)' in reason, reason
    finally:
        r.close()


def test_a_goal_pose_over_its_time_budget_is_refused(ros_context, monkeypatch):
    """pose_solve_budget_s bounds the compute time on a starved machine (simulated clock)."""
    r = Rig(ros_context, overrides=[Parameter('pose_solve_budget_s', value=0.5)])
    try:
        r.odom(0.0, 0.0)
        looks = []

        def clock():
            # 0.125 s per look (exact in binary): the first starts the budget, then one look
            # per residual evaluation; the 5th evaluation is past the 0.5 s.
            looks.append(1)
            return 0.125 * len(looks)

        monkeypatch.setattr(pin, '_wall_s', clock)
        status, paths = r.send_pose((0.3, 0.2), QUARTER_TURN)
        _assert_refused_no_last(status, paths, 'goal_pose rejected', 'work budget',
                                'its time used up')
        assert values_from_status(status)['pose_solve_evaluations'] == '5'
        monkeypatch.setattr(pin, '_wall_s', time.monotonic)
        # Sent again on purpose: stamped, so not a repeat of the refused one (those within
        # path_input.DUPLICATE_WINDOW_NS are the same goal, acted on once).
        status, paths = r.send_pose((0.3, 0.2), QUARTER_TURN, stamp_ns=1)
        assert _level(status) == OK and len(paths) == 1, 'a real clock: solved'
    finally:
        r.close()


# --- closed-loop pose goals (issue 13, part 1) ---------------------------------------------
# The rig plays the generator (goal_events) and the robot (odom). Nothing here is timed: every
# step waits on a condition, and the robot's "measured" attitude is whatever the test says.

def _yaw(angle):
    return (0.0, 0.0, math.sin(angle / 2.0), math.cos(angle / 2.0))


def _entries(rig, goal_id):
    return [r for r in _goals(rig) if r.goal_id == goal_id]


def _start_pose_goal(rig, xy, quat):
    status, paths = rig.send_pose(xy, quat)
    assert _level(status) == OK and len(paths) == 1, status.message
    assert rig.spin_until(lambda: bool(_goals(rig)))
    goal = _goals(rig)[-1]
    rig.event_pub.publish(String(data=format_event(goal.goal_id, GoalEvent.EXECUTING, 'plan')))
    assert rig.spin_until(lambda: _goals(rig)[-1].status == GoalStatus.STATUS_EXECUTING)
    return goal, paths[0]


def _plan_ends(rig, goal, at_xy, at_quat):
    """Bring the robot to rest at (at_xy, at_quat); the generator says the plan ran out."""
    # The last check's odom subscription retired (destroyed by a 0.5 s housekeeping timer):
    # otherwise its queued messages of the old attitude would answer the new request.
    assert rig.spin_until(lambda: rig.odom_pub.get_subscription_count() == 0, 60.0)
    n_paths = len(rig.paths)
    rig.odom(*at_xy, at_quat)
    rig.event_pub.publish(String(data=format_event(goal.goal_id, GoalEvent.SUCCEEDED,
                                                   'the plan ran to its end')))
    return n_paths


def _wait_outcome(rig, goal, n_paths):
    """Wait for a corrective contact path (returned) or the goal's end (None)."""
    assert rig.spin_until(lambda: len(rig.paths) > n_paths
                          or _entries(rig, goal.goal_id)[0].status
                          in (GoalStatus.STATUS_SUCCEEDED, GoalStatus.STATUS_ABORTED), 30.0), \
        'the end of a pose plan is answered: a correction or the goal ended'
    return rig.paths[n_paths] if len(rig.paths) > n_paths else None


def _take(rig, goal, path):
    """Play the generator taking a corrective contact path (as it does: ACCEPTED entries)."""
    stamp = stamp_to_ns(path.header.stamp)
    assert rig.spin_until(lambda: any(r.stamp_ns == stamp for r in _goals(rig)))
    entry = next(r for r in _goals(rig) if r.stamp_ns == stamp)
    assert entry.goal_id == goal.goal_id and entry.status == GoalStatus.STATUS_ACCEPTED, (
        'a correction is listed under its own stamp, same goal, ACCEPTED until taken')
    rig.event_pub.publish(String(data=format_event(goal.goal_id, GoalEvent.EXECUTING, 'plan')))
    assert rig.spin_until(lambda: next(r for r in _goals(rig) if r.stamp_ns == stamp).status
                          == GoalStatus.STATUS_EXECUTING)


def test_a_pose_plan_ending_off_the_goal_attitude_gets_a_correction_from_the_measured_state(
        rig):
    goal_xy, goal_q = (0.3, 0.2), QUARTER_TURN
    rig.odom(0.0, 0.0)
    goal, _ = _start_pose_goal(rig, goal_xy, goal_q)
    # The plan ends 4 mm short and 0.15 rad (8.6 deg) off in yaw: above the 0.035 rad.
    measured_xy, measured_q = (0.304, 0.2), _yaw(math.pi / 2 + 0.15)
    n = _plan_ends(rig, goal, measured_xy, measured_q)
    path = _wait_outcome(rig, goal, n)
    assert path is not None, 'an attitude 0.15 rad off must be corrected'
    got = path_to_poses(path)
    np.testing.assert_allclose(got.xy[0], measured_xy, atol=1e-9,
                               err_msg='the correction starts at the measured position')
    np.testing.assert_allclose(got.xy[-1], goal_xy, atol=1e-6)
    # Rolled from the measured attitude, the corrective polyline ends at the goal's.
    end_q = roll_polyline(measured_q, got.xy, 0.1)[-1]
    assert orientation_error(end_q, goal_q) < 1e-6, (
        'the corrective polyline rolls the measured attitude onto the goal (holonomy)')
    first = _entries(rig, goal.goal_id)[0]
    assert first.stamp_ns == goal.stamp_ns and first.status == GoalStatus.STATUS_EXECUTING, (
        'the goal stays EXECUTING while it is being corrected')
    values = rig.node._collect().values
    assert values['pose_corrections'] == 1 and values['pose_attitude_errors_rad'] == '0.15000'
    _take(rig, goal, path)
    # The correction lands within tolerance (0.01 rad): the goal succeeds, errors reported.
    n = _plan_ends(rig, goal, goal_xy, _yaw(math.pi / 2 + 0.01))
    assert _wait_outcome(rig, goal, n) is None
    assert all(r.status == GoalStatus.STATUS_SUCCEEDED for r in _entries(rig, goal.goal_id))
    values = rig.node._collect().values
    assert values['pose_attitude_errors_rad'] == '0.15000, 0.01000'
    assert values['pose_final_attitude_error_rad'] == '0.01000'
    assert values['pose_check'].startswith('succeeded: attitude error 0.0100 rad')
    assert rig.spin_until(lambda: _reasons(rig).get(goal.goal_id, (None,))[0]
                          is GoalEvent.SUCCEEDED)


def test_a_pose_plan_ending_within_tolerance_is_not_corrected(rig):
    rig.odom(0.0, 0.0)
    goal, _ = _start_pose_goal(rig, (0.3, 0.2), QUARTER_TURN)
    n = _plan_ends(rig, goal, (0.301, 0.2), _yaw(math.pi / 2 - 0.02))   # 0.02 < 0.035 rad
    assert _wait_outcome(rig, goal, n) is None
    rig.spin_until(lambda: False, 0.3)
    assert len(rig.paths) == n, 'no corrective contact path within tolerance'
    assert [r.status for r in _entries(rig, goal.goal_id)] == [GoalStatus.STATUS_SUCCEEDED]
    values = rig.node._collect().values
    assert values['pose_corrections'] == 0
    assert values['pose_final_attitude_error_rad'] == '0.02000'
    assert values['pose_final_position_error_m'] == '0.00100'


def test_an_unreachable_tolerance_stops_after_max_corrections_with_a_warn(ros_context):
    # 1e-6 rad cannot be reached by a robot that ends 0.05, 0.04, 0.03 rad off: 2 corrections,
    # then ABORTED with the documented reason; the loop never runs away.
    r = Rig(ros_context, overrides=[Parameter('pose_goal.orientation_tolerance_rad',
                                              value=1e-6),
                                    Parameter('pose_goal.max_corrections', value=2)])
    try:
        r.odom(0.0, 0.0)
        goal, _ = _start_pose_goal(r, (0.3, 0.2), QUARTER_TURN)
        for k, off in enumerate((0.05, 0.04, 0.03)):
            n = _plan_ends(r, goal, (0.3, 0.2), _yaw(math.pi / 2 + off))
            path = _wait_outcome(r, goal, n)
            if k < 2:
                assert path is not None, f'correction {k + 1} of 2'
                _take(r, goal, path)
            else:
                assert path is None, 'no third correction: max_corrections = 2'
        assert all(e.status == GoalStatus.STATUS_ABORTED for e in _entries(r, goal.goal_id))
        assert len(_entries(r, goal.goal_id)) == 3, 'the goal and its 2 corrections'
        assert r.spin_until(lambda: _reasons(r).get(goal.goal_id, (None,))[0]
                            is GoalEvent.ABORTED)
        assert _reasons(r)[goal.goal_id][1] == ('orientation tolerance not reached: '
                                                '0.0300 rad after 2 corrections')
        status = [d for d in r.diags if d.values][-1]
        assert _level(status) == WARN and 'max_corrections = 2' in status.message, \
            status.message
        assert values_from_status(status)['pose_attitude_errors_rad'] == \
            '0.05000, 0.04000, 0.03000'
        assert r.spin_until(lambda: False, 0.3) is False and len(r.paths) == n
    finally:
        r.close()


def _first_correction_ends(rig, yaw_error):
    """Run a pose goal whose plan ends 0.1 rad off and its correction ``yaw_error`` off."""
    rig.odom(0.0, 0.0)
    goal, _ = _start_pose_goal(rig, (0.3, 0.2), QUARTER_TURN)
    path = _wait_outcome(rig, goal, _plan_ends(rig, goal, (0.3, 0.2), _yaw(math.pi / 2 + 0.1)))
    assert path is not None
    _take(rig, goal, path)
    n = _plan_ends(rig, goal, (0.3, 0.2), _yaw(math.pi / 2 - yaw_error))
    return goal, _wait_outcome(rig, goal, n)


def test_a_correction_a_little_worse_is_tried_again(rig):
    """Near the tolerance an outcome is tracking noise: one worse draw is not divergence."""
    _, path = _first_correction_ends(rig, 0.15)                      # worse, not 2x
    assert path is not None, 'a second correction is planned'
    assert rig.node._track is not None and len(rig.node._track.stamps_ns) == 2


def test_diverging_corrections_end_the_goal(rig):
    goal, path = _first_correction_ends(rig, 0.25)                  # over 2 x 0.1
    assert path is None, 'a diverging correction is not repeated'
    assert _entries(rig, goal.goal_id)[0].status == GoalStatus.STATUS_ABORTED
    # the status of the ended goal: a diagnostic published after it (not one already in flight)
    n = len(rig.diags)
    rig.node._diag.publish()
    assert rig.spin_until(lambda: any(d.values for d in rig.diags[n:]), 60.0)
    status = [d for d in rig.diags[n:] if d.values][-1]
    assert _level(status) == WARN and 'diverging: 0.1000 -> 0.2500 rad' in status.message


def test_an_orientation_only_goal_gets_a_loop_back_to_the_same_position(rig):
    """Same position, 90 deg about the vertical: the shell cannot spin, so it rolls a loop."""
    rig.odom(0.2, 0.1)
    status, paths = rig.send_pose((0.2, 0.1), QUARTER_TURN)
    assert _level(status) == OK and len(paths) == 1, status.message
    xy = path_to_poses(paths[0]).xy
    np.testing.assert_allclose(xy[0], [0.2, 0.1], atol=1e-9)
    np.testing.assert_allclose(xy[-1], [0.2, 0.1], atol=1e-6, err_msg='a closed loop')
    assert len(xy) >= 4 and path_length(xy) > 0.05, 'a loop, not a spin on the spot'
    end_q = roll_polyline((0.0, 0.0, 0.0, 1.0), xy, 0.1)[-1]
    assert orientation_error(end_q, QUARTER_TURN) < 1e-6, (
        'the loop turns the shell by a quarter turn about the vertical (holonomy)')


def test_a_repeated_goal_is_one_goal_and_every_goal_is_republished_for_the_recorder(rig):
    """
    A sender repeating its goal (ros2 topic pub --times 5) gives one goal; all are recorded.

    A short-lived publisher cannot know when path_input has matched it, so the README's
    command-line goals are sent five times, one second apart: the first delivery is acted on,
    its repeats are not (no replanning, no superseded goals). Every goal acted on is
    republished latched, so a recorder that subscribes late still records it.
    """
    rig.odom(0.0, 0.0)
    goal = xy_to_path([[0.0, 0.0], [0.6, 0.0]], 'odom', 0)
    assert rig.spin_until(lambda: rig.path_pub.get_subscription_count() > 0, 60.0)
    for _ in range(3):
        rig.path_pub.publish(goal)
    assert rig.spin_until(lambda: rig.node._counts['duplicate_deliveries'] == 2, 30.0)
    assert rig.spin_until(lambda: rig.paths, 30.0)
    other = xy_to_path([[0.0, 0.0], [0.0, 0.4]], 'odom', 0)
    rig.path_pub.publish(other)
    assert rig.spin_until(lambda: len(rig.paths) == 2, 30.0), 'another goal is a new goal'
    rig.spin_until(lambda: False, 0.3)
    assert rig.node._counts['goal_paths'] == 2 and len(rig.paths) == 2, (
        'two goals, two contact paths: a repeat is not a new goal')
    assert len(_goals(rig)) == 2 and _goals(rig)[0].status == GoalStatus.STATUS_CANCELED
    received = []
    rig.peer.create_subscription(Path, 'received_goal_path', received.append,
                                 RECEIVED_GOALS_QOS)
    assert rig.spin_until(lambda: len(received) == 2, 30.0)
    assert received == [goal, other], 'the goals acted on, as received'


# --- mode: continuous (issue 16) ----------------------------------------------------------

def test_continuous_mode_keeps_every_pose_of_a_dense_path(ros_context):
    dense = np.column_stack([np.linspace(0.0, 1.0, 101), 0.002 * np.sin(np.arange(101))])
    kept = {}
    for mode in ('polyline', 'continuous'):
        r = Rig(ros_context, overrides=[Parameter('mode', value=mode)],
                namespace=f'/pi_{mode}')
        try:
            r.odom()
            status, paths = r.send_path(dense)
            assert _level(status) == OK, status.message
            kept[mode] = path_to_poses(paths[0]).xy
        finally:
            r.close()
    assert len(kept['polyline']) == 2, 'polyline mode merges poses within 1 cm of the line'
    # continuous: every pose but those within start_tolerance_m of the robot (the first)
    np.testing.assert_allclose(kept['continuous'], np.vstack([[0.0, 0.0], dense[1:]]),
                               atol=1e-12)


def test_continuous_mode_refuses_an_oriented_goal_pose_and_takes_a_position_only_one(
        ros_context):
    r = Rig(ros_context, overrides=[Parameter('mode', value='continuous')])
    try:
        r.odom()
        r.send_path([[0.0, 0.0], [0.5, 0.0]])
        status, paths = r.send_pose((0.4, -0.3), (0.0, 0.0, 0.3826834, 0.9238795))
        _assert_refused(r, status, paths, "mode 'polyline'", 'all-zero quaternion')
        status, paths = r.send_pose((0.4, -0.3), (0.0, 0.0, 0.0, 0.0))
        assert _level(status) == OK, status.message
        np.testing.assert_allclose(path_to_poses(paths[0]).xy, [[0, 0], [0.4, -0.3]])
    finally:
        r.close()
