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
trajectory_generator in-process: plans from the current state, the replanning policy, refusals.

A peer node plays a robot at rest (odom + joint_states) and sends contact paths; the plans are
read back from the published messages with the controller's adapter.
"""

import math
from pathlib import Path as FsPath
import re
import time

from action_msgs.msg import GoalStatusArray
from diagnostic_msgs.msg import DiagnosticArray
from nav_msgs.msg import Odometry, Path
import numpy as np
import pytest
from rclpy.executors import SingleThreadedExecutor
from rclpy.node import Node
from rclpy.parameter import Parameter

from ros_sphere_robot.adapters.diagnostics import ERROR, OK
from ros_sphere_robot.adapters.goal_status import records_to_status_array
from ros_sphere_robot.adapters.paths import path_to_poses, stamp_to_ns, xy_to_path
from ros_sphere_robot.adapters.qos import (GOAL_EVENTS_QOS, GOAL_STATUS_QOS, LATCHED_QOS,
                                           MODE_QOS, STATE_QOS)
from ros_sphere_robot.adapters.state import joint_state_from_state, odometry_from_state
from ros_sphere_robot.adapters.trajectory import messages_to_trajectory
from ros_sphere_robot.core.goals import GoalBook, GoalEvent, parse_event
from ros_sphere_robot.core.model import SphereParams, SphereState
from ros_sphere_robot.core.orientation import orientation_error, roll_polyline
from ros_sphere_robot.core.paths import contact_path, PathLimits
from ros_sphere_robot.core.planner import PlanLimits
from ros_sphere_robot.core.reference import (ContinuousOptions, plan_continuous,
                                             ReferenceOptions)
from ros_sphere_robot.nodes import trajectory_generator_node as tgn
from ros_sphere_robot.nodes.trajectory_generator_node import TrajectoryGeneratorNode
from ros_sphere_robot.tools.curve_paths import quarter_circle_line

from sensor_msgs.msg import JointState
from std_msgs.msg import String
from trajectory_msgs.msg import JointTrajectory, MultiDOFJointTrajectory
from visualization_msgs.msg import MarkerArray
import yaml

pytestmark = pytest.mark.ros
CONFIG = FsPath(__file__).resolve().parents[2] / 'config' / 'trajectory_generator.yaml'
R = 0.1


class Rig:
    """A generator node plus a peer that plays a robot at rest and listens to the plans."""

    def __init__(self, ctx, overrides=(), cli_args=None, namespace='/tg_test'):
        self.node = TrajectoryGeneratorNode(context=ctx, namespace=namespace,
                                            parameter_overrides=list(overrides),
                                            cli_args=cli_args)
        self.peer = Node('peer', context=ctx, namespace=namespace)
        self.executor = SingleThreadedExecutor(context=ctx)
        self.executor.add_node(self.node)
        self.executor.add_node(self.peer)
        self.joints, self.shells, self.paths, self.markers, self.diags = [], [], [], [], []
        sub = self.peer.create_subscription
        sub(JointTrajectory, 'planned_trajectory', self.joints.append, LATCHED_QOS)
        sub(MultiDOFJointTrajectory, 'planned_shell_trajectory', self.shells.append,
            LATCHED_QOS)
        sub(Path, 'planned_path', self.paths.append, LATCHED_QOS)
        sub(MarkerArray, 'markers', self.markers.append, 10)
        sub(DiagnosticArray, 'diagnostics', lambda m: self.diags.extend(m.status), 10)
        self.odom_pub = self.peer.create_publisher(
            Odometry, 'odom', STATE_QOS)
        self.joint_pub = self.peer.create_publisher(JointState, 'joint_states', STATE_QOS)
        self.path_pub = self.peer.create_publisher(Path, 'contact_path', LATCHED_QOS)
        # The peer plays path_input's goal book too: a contact path is planned only while its
        # goal (named by the header stamp) is listed as accepted on goal_status.
        self.book = GoalBook()
        self.status_pub = self.peer.create_publisher(GoalStatusArray, 'goal_status',
                                                     GOAL_STATUS_QOS)
        self.events = []
        sub(String, 'goal_events', lambda m: self.events.append(parse_event(m.data)),
            GOAL_EVENTS_QOS)
        self.state = SphereState()
        self.state_timer = self.peer.create_timer(0.02, self._publish_state)

    def _publish_state(self):
        stamp = self.peer.get_clock().now().to_msg()
        self.odom_pub.publish(odometry_from_state(self.state, stamp, R))
        self.joint_pub.publish(joint_state_from_state(self.state, [0.0, 0.0], stamp))

    def spin_until(self, cond, timeout=60.0):
        end = time.monotonic() + timeout
        while time.monotonic() < end:
            self.executor.spin_once(timeout_sec=0.01)
            if cond():
                return True
        return False

    def send(self, points, frame='odom', expect_plan=True):
        n_plans, n_diag = len(self.joints), len(self.diags)
        assert self.spin_until(lambda: self.path_pub.get_subscription_count() > 0, 60.0), \
            'the node subscribes to its input'
        self.publish_goal(points, frame)
        if expect_plan:
            n_paths = len(self.paths)
            assert self.spin_until(lambda: len(self.joints) > n_plans
                                   and len(self.shells) > n_plans
                                   and len(self.paths) > n_paths, 60.0), 'no plan published'
            return messages_to_trajectory(self.joints[-1], self.shells[-1])
        assert self.spin_until(lambda: any(d.values for d in self.diags[n_diag:]), 60.0)
        self.spin_until(lambda: False, 0.2)
        assert len(self.joints) == n_plans, 'a refused path must not publish a plan'
        return [d for d in self.diags[n_diag:] if d.values][-1]

    def publish_goal(self, points, frame='odom'):
        """Publish a contact path and its goal, accepted, as path_input does; return it."""
        goal = self.book.add(self.node.get_clock().now().nanoseconds)
        for old in self.book.active()[:-1]:
            self.book.apply(old.goal_id, GoalEvent.SUPERSEDED)
        self.path_pub.publish(xy_to_path(np.asarray(points, dtype=float), frame,
                                         goal.stamp_ns))
        self.publish_status()
        return goal

    def publish_status(self):
        self.status_pub.publish(records_to_status_array(self.book.records()))

    def close(self):
        self.executor.shutdown()
        self.peer.destroy_node()
        self.node.destroy_node()


@pytest.fixture
def rig(ros_context):
    r = Rig(ros_context)
    yield r
    r.close()


def _level(status):
    return int.from_bytes(status.level, 'little')


def test_plan_from_rest_reaches_the_goal_and_rests(rig):
    before = rig.node.get_clock().now().nanoseconds
    traj, start_ns = rig.send([[0.0, 0.0], [0.5, 0.0], [0.8, 0.3]])
    delay = rig.node._cfg.value.start_delay_s
    assert start_ns >= before, 'the message stamp is the node clock at publication'
    first, last = traj.sample(0.0), traj.sample(traj.duration)
    np.testing.assert_allclose(first.position, [0, 0], atol=1e-9,
                               err_msg='the plan starts at the measured position')
    np.testing.assert_allclose(last.position, [0.8, 0.3], atol=1e-6)
    assert np.linalg.norm(last.omega) < 1e-9 and np.linalg.norm(last.q_dot) < 1e-9, \
        'the plan ends at rest'
    # The robot holds still for start_delay_s, then rolls along +x.
    hold = traj.sample(0.9 * delay)
    np.testing.assert_allclose(hold.position, [0, 0], atol=1e-9)
    quat = roll_polyline([0, 0, 0, 1.0], [[0, 0], [0.5, 0], [0.8, 0.3]], R)[-1]
    assert orientation_error(last.quaternion, quat) < 1e-6, \
        'the shell ends in the orientation that rolling the polyline without slip implies'
    path = path_to_poses(rig.paths[-1])
    np.testing.assert_allclose(path.xy[-1], [0.8, 0.3], atol=1e-6)
    assert rig.spin_until(lambda: rig.markers, 60.0), 'the path marker is published'
    assert rig.markers[-1].markers[0].ns == 'planned_path'


def test_new_path_while_moving_keeps_the_current_segment(ros_context):
    r = Rig(ros_context, overrides=[Parameter('start_delay_s', value=0.0),
                                    Parameter('replan_margin_s', value=0.0)])
    try:
        old, old_start = r.send([[0.0, 0.0], [0.5, 0.0], [0.8, 0.3]])
        rest_ns = r.node._schedule.rest_points_ns()  # start, end of segment 0, end
        assert len(rest_ns) == 3
        new, new_start = r.send([[0.2, 0.0], [0.8, -0.3]])
        assert r.node._counts['replans'] == 1
        # The cut is the end of segment 0 (robot at rest at (0.5, 0)); before it the new
        # message repeats the old plan, after it the new path is rolled from (0.5, 0).
        boundary_ns = int(rest_ns[1])
        assert new_start < boundary_ns, 'the replan arrives during segment 0'
        ts_abs = np.linspace(new_start, boundary_ns, 50)
        a = old.sample_many((ts_abs - old_start) / 1e9)
        b = new.sample_many((ts_abs - new_start) / 1e9)
        assert np.abs(a.position - b.position).max() < 1e-6, \
            'the swing under way must not change'
        at_cut = new.sample((boundary_ns - new_start) / 1e9)
        np.testing.assert_allclose(at_cut.position, [0.5, 0.0], atol=1e-6)
        # Rolled 0.5 m, the shell turned 5 rad and q1 with it: the new plan starts from the
        # running plan's gimbal angles, not their principal values (a 2 pi jump in q1 at the
        # cut, which a controller sampling between the 200 Hz samples read as a whip).
        cut_s = (boundary_ns - new_start) / 1e9
        q_before, q_after = new.sample(cut_s - 0.01).q, new.sample(cut_s + 0.01).q
        assert abs(at_cut.q[0]) > math.pi, f'the test rolls q1 past pi: {at_cut.q}'
        assert np.abs(q_after - q_before).max() < 0.1, (
            f'the gimbal angles jump at the cut: {q_before} -> {q_after}')
        np.testing.assert_allclose(new.sample(new.duration).position, [0.8, -0.3], atol=1e-6,
                                   err_msg='then it goes to the new goal (pose 0 is skipped)')
    finally:
        r.close()


def test_planning_slower_than_every_rest_point_is_refused(ros_context, monkeypatch):
    """When planning outlasts the margin at every rest point tried, the running plan stays."""
    # slow planning, but within its budget (1.5 s of 5 s per try)
    r = Rig(ros_context, overrides=[Parameter('start_delay_s', value=0.0),
                                    Parameter('replan_margin_s', value=0.0),
                                    Parameter('planning_budget_s', value=5.0)])
    try:
        # 8 segments of about 1 s: still rolling after three slow plans (4.5 s)
        r.send([[0.0, 0.0]] + [[0.3 * k, 0.3 * (k % 2)] for k in range(1, 9)])
        before = list(r.node._schedule.pieces)
        real = tgn.plan_polyline

        def slow(*args, **kwargs):
            # each rest point is ~1 s ahead at most: planning outlasts it
            time.sleep(1.5)
            return real(*args, **kwargs)

        monkeypatch.setattr(tgn, 'plan_polyline', slow)
        n_diag = len(r.diags)
        r.send([[0.0, 0.0], [0.5, 0.5]], expect_plan=False)
        assert r.spin_until(lambda: any(_level(d) == ERROR and 'outlasted replan_margin_s'
                                        in d.message for d in r.diags[n_diag:]), 10.0)
        assert r.node._schedule.pieces == before, 'the running plan is kept'
    finally:
        r.close()


def test_unreachable_path_is_refused_and_the_last_plan_kept(ros_context):
    # One swing of at most 0.5 s reaches about 0.1 m: a 0.6 m segment cannot be planned.
    r = Rig(ros_context, overrides=[Parameter('limits.max_duration_s', value=0.5),
                                    Parameter('limits.max_swings', value=1)])
    try:
        r.send([[0.0, 0.0], [0.05, 0.0]])
        good = r.joints[-1]
        status = r.send([[0.0, 0.0], [0.6, 0.0]], expect_plan=False)
        assert _level(status) == ERROR and 'cannot be planned' in status.message, \
            status.message
        assert r.joints[-1] is good, 'the last good plan stays published'
        values = {kv.key: kv.value for kv in status.values}
        assert values['rejected'] == '1' and 'cannot be planned' in values['last_error']
    finally:
        r.close()


@pytest.mark.parametrize('points, frame, words', [
    ([[0.0, 0.0], [0.4, 0.0]], 'map', ("'map'",)),
    ([[0.0, 0.0]], 'odom', ('single pose',)),
    ([[0.0, 0.0], [float('nan'), 0.0]], 'odom', ('not finite',)),
])
def test_malformed_contact_paths_are_refused(rig, points, frame, words):
    status = rig.send(points, frame=frame, expect_plan=False)
    assert _level(status) == ERROR
    for w in words:
        assert w in status.message, status.message


def test_waits_for_the_robot_state(ros_context):
    r = Rig(ros_context)
    try:
        r.peer.destroy_timer(r.state_timer)  # no state at all
        assert r.spin_until(lambda: r.path_pub.get_subscription_count() > 0, 60.0), \
            'the node subscribes to its input'
        r.publish_goal([[0.0, 0.0], [0.3, 0.0]])
        r.spin_until(lambda: r.node._pending is not None, 3.0)
        assert not r.joints, 'no plan without a current state'
        r.peer.create_timer(0.02, r._publish_state)
        assert r.spin_until(lambda: r.joints, 20.0), 'the path is planned once the state comes'
    finally:
        r.close()


def test_out_of_range_parameters_at_start_and_runtime(ros_context):
    r = Rig(ros_context, overrides=[Parameter('sample_rate_hz', value=0.0)])
    try:
        assert r.node._cfg.value.sample_rate_hz == 200.0
        diag = r.node._diag.publish().status[0]
        assert _level(diag) == ERROR and 'sample_rate_hz' in diag.message
        res = r.node.set_parameters([Parameter('limits.max_swing_rad', value=10.0)])[0]
        assert not res.successful and r.node._limits.value.max_swing_rad == 1.2
        diag = r.node._diag.publish().status[0]
        assert _level(diag) == ERROR and 'limits.max_swing_rad' in diag.message
    finally:
        r.close()


def test_config_file_applies_to_a_namespaced_node(ros_context):
    r = Rig(ros_context, cli_args=['--ros-args', '--params-file', str(CONFIG)],
            namespace='/robot9')
    try:
        assert not r.node.parameter_errors, r.node.parameter_errors
        assert r.node._cfg.value.diagnostics_rate_hz == 2.0
        assert _level(r.node._diag.publish().status[0]) == OK
    finally:
        r.close()


def test_stamp_is_node_time(rig):
    traj, start_ns = rig.send([[0.0, 0.0], [0.3, 0.0]])
    assert abs(start_ns - rig.node.get_clock().now().nanoseconds) < 5e9
    assert stamp_to_ns(rig.paths[-1].header.stamp) == start_ns


def test_swing_shape_parameter_selects_the_swing(ros_context):
    """reference.swing_shape: both shapes roll to the goal; they differ; a bad name is refused."""
    points = [[0.0, 0.0], [0.6, 0.0]]
    trajs = {}
    for shape in ('optimised', 'beta44'):
        r = Rig(ros_context, overrides=[Parameter('reference.swing_shape', value=shape)])
        try:
            assert r.node._options.value.swing_shape == shape
            traj, _ = r.send(points)
            np.testing.assert_allclose(traj.sample(traj.duration).position, [0.6, 0.0],
                                       atol=1e-6)
            trajs[shape] = traj
            if shape == 'beta44':
                res = r.node.set_parameters([Parameter('reference.swing_shape',
                                                       value='spline')])[0]
                assert not res.successful and 'swing_shape' in res.reason
                assert r.node._options.value.swing_shape == 'beta44', 'last good value kept'
        finally:
            r.close()
    opt, beta = trajs['optimised'], trajs['beta44']
    assert opt.duration == pytest.approx(beta.duration, abs=1e-9), 'same durations'
    t = np.linspace(0.0, opt.duration, 400)
    q_opt = np.array([opt.sample(tt).q for tt in t])
    q_beta = np.array([beta.sample(tt).q for tt in t])
    assert np.abs(q_opt - q_beta).max() > 1e-3, 'the two shapes give different pendulum paths'


def _min_distance(traj, point):
    t = np.linspace(0.0, traj.duration, 2000)
    pos = np.array([traj.sample(v).position for v in t])
    return float(np.min(np.hypot(pos[:, 0] - point[0], pos[:, 1] - point[1])))


@pytest.mark.parametrize('when', ['mid_plan', 'after_the_plan_ended'])
def test_a_safe_stop_drops_the_plan_and_resume_plans_the_rest_from_the_robot(ros_context,
                                                                             when):
    r = Rig(ros_context, overrides=[Parameter('start_delay_s', value=0.0)])
    mode = r.peer.create_publisher(String, 'control_mode', MODE_QOS)
    try:
        traj, start_ns = r.send([[0.0, 0.0], [0.5, 0.0], [0.8, 0.3]])
        if when == 'mid_plan':
            stop_ns = start_ns + int(0.3 * traj.segment_boundaries[-1] * 1e9)
        else:
            stop_ns = start_ns + int(traj.duration * 1e9) + 1_000_000
        assert r.spin_until(lambda: r.node._now_ns() >= stop_ns, 30.0)
        n = len(r.joints)
        mode.publish(String(data='stopping: test fault'))
        assert r.spin_until(lambda: len(r.joints) > n, 60.0), 'the dropped plan is replaced'
        assert not r.joints[-1].points, 'by an empty (latched) plan: nothing runs it again'
        # The brake left the robot somewhere short of the rest of the path; it resumes.
        r.state = SphereState.at_rest(0.3, 0.05) if when == 'mid_plan' else \
            SphereState.at_rest(0.75, 0.25)
        n = len(r.joints)
        mode.publish(String(data='stopped: test fault'))
        mode.publish(String(data='resume'))
        assert r.spin_until(lambda: len(r.joints) > n and r.joints[-1].points and r.shells
                            and r.shells[-1].header.stamp == r.joints[-1].header.stamp,
                            20.0), 'resume plans the rest of the path'
        new, _ = messages_to_trajectory(r.joints[-1], r.shells[-1])
        np.testing.assert_allclose(new.sample(0.0).position, r.state.position, atol=1e-9,
                                   err_msg='planned from where the robot stopped')
        np.testing.assert_allclose(new.sample(new.duration).position, [0.8, 0.3], atol=1e-6,
                                   err_msg='to the goal of the interrupted path')
        if when == 'mid_plan':
            assert _min_distance(new, (0.5, 0.0)) < 1e-3, \
                'the vertex that was still ahead is visited, not cut'
    finally:
        r.close()


def test_a_goal_waiting_for_the_state_when_a_stop_comes_is_planned_on_resume(ros_context):
    r = Rig(ros_context, overrides=[Parameter('start_delay_s', value=0.0)])
    mode = r.peer.create_publisher(String, 'control_mode', MODE_QOS)
    try:
        r.state_timer.cancel()                    # the robot's state stops for a moment
        assert r.spin_until(lambda: r.path_pub.get_subscription_count() > 0, 60.0), \
            'the node subscribes to its input'
        r.publish_goal(np.array([[0.0, 0.0], [0.4, 0.0]]))
        assert r.spin_until(lambda: r.node._pending is not None, 60.0), 'waiting for the state'
        mode.publish(String(data='stopping: test stall'))
        assert r.spin_until(lambda: r.node._pending is None, 60.0)
        r.state_timer.reset()
        n = len(r.joints)
        mode.publish(String(data='stopped: test stall'))
        mode.publish(String(data='resume'))
        assert r.spin_until(lambda: len(r.joints) > n and r.joints[-1].points and r.shells
                            and r.shells[-1].header.stamp == r.joints[-1].header.stamp,
                            20.0), 'the goal that was waiting is planned on resume, not lost'
        new, _ = messages_to_trajectory(r.joints[-1], r.shells[-1])
        np.testing.assert_allclose(new.sample(new.duration).position, [0.4, 0.0], atol=1e-6)
    finally:
        r.close()


def test_the_goal_ends_when_the_plan_the_controller_retimed_ends(ros_context):
    """A late plan the controller runs from its first use: SUCCEEDED follows the robot."""
    r = Rig(ros_context, overrides=[Parameter('start_delay_s', value=0.0)])
    mode = r.peer.create_publisher(String, 'control_mode', MODE_QOS)
    try:
        traj, start_ns = r.send([[0.0, 0.0], [0.3, 0.0]])
        goal = r.book.records()[-1]
        stamp_ns = stamp_to_ns(r.joints[-1].header.stamp)
        late_ns = 1_500_000_000
        mode.publish(String(data=f'retimed: plan {stamp_ns - 1} started 7 ns late'))
        mode.publish(String(data=f'retimed: plan {stamp_ns} started {late_ns} ns late'))
        assert r.spin_until(lambda: r.node._counts['plans_retimed'] == 1, 60.0), \
            'the notice of this plan is taken (the other one names another plan)'
        end_ns = start_ns + int(traj.duration * 1e9)

        def succeeded():
            return any(g == goal.goal_id and e is GoalEvent.SUCCEEDED for g, e, _ in r.events)
        assert r.spin_until(succeeded, 30.0)
        assert r.node._now_ns() >= end_ns + late_ns, 'not at the end of the plan as published'
        # a refused plan: its goal is aborted with the controller's reason
        r.send([[0.3, 0.0], [0.6, 0.0]])
        goal = r.book.records()[-1]
        stamp_ns = stamp_to_ns(r.joints[-1].header.stamp)
        mode.publish(String(data=f'refused: plan {stamp_ns}: it ended 2 s before its first '
                                 'use (a finished plan)'))
        assert r.spin_until(lambda: any(g == goal.goal_id and e is GoalEvent.ABORTED
                                        and 'did not execute the plan: it ended 2 s' in why
                                        for g, e, why in r.events), 5.0), r.events
        assert not r.node._schedule, 'nothing is taken to run'
    finally:
        r.close()


def _restart(r):
    """Destroy the generator and start a new one in its place (a kill and restart)."""
    r.executor.remove_node(r.node)
    r.node.destroy_node()
    r.node = TrajectoryGeneratorNode(context=r.peer.context, namespace='/tg_test')
    r.executor.add_node(r.node)


@pytest.mark.parametrize('ended', ['succeeded', 'superseded', 'executing'])
def test_a_restarted_generator_never_plans_a_latched_contact_path_again(ros_context, ended):
    r = Rig(ros_context, overrides=[Parameter('start_delay_s', value=0.0)])
    try:
        traj, start_ns = r.send([[0.0, 0.0], [0.3, 0.0]])
        goal = r.book.records()[-1]
        assert r.spin_until(lambda: any(g == goal.goal_id and e is GoalEvent.EXECUTING
                                        for g, e, _ in r.events), 5.0), 'planned: executing'
        if ended == 'succeeded':
            end_ns = start_ns + int(traj.duration * 1e9)
            assert r.spin_until(lambda: any(g == goal.goal_id and e is GoalEvent.SUCCEEDED
                                            for g, e, _ in r.events), 30.0), \
                'the plan ran to its end: the generator says succeeded'
            assert r.node._now_ns() >= end_ns
            r.book.apply(goal.goal_id, GoalEvent.SUCCEEDED)
        elif ended == 'superseded':
            r.book.apply(goal.goal_id, GoalEvent.SUPERSEDED)
        else:
            r.book.apply(goal.goal_id, GoalEvent.EXECUTING)
        r.publish_status()
        r.state = SphereState.at_rest(0.3, 0.0)
        _restart(r)
        n = len(r.joints)
        # the new node reads the latched contact path and goal status, and plans nothing
        assert r.spin_until(lambda: r.node._counts['stale_contact_paths'] == 1, 60.0), \
            r.node._counts
        r.spin_until(lambda: False, 1.0)
        assert len(r.joints) == n and r.node._counts['plans'] == 0, (
            f'a contact path whose goal is {ended} must never become a plan again')
    finally:
        r.close()


def test_a_contact_path_waits_for_its_goal_status_and_a_refusal_aborts_it(ros_context):
    r = Rig(ros_context)
    try:
        assert r.spin_until(lambda: r.path_pub.get_subscription_count() > 0, 60.0), \
            'the node subscribes to its input'
        goal = r.book.add(r.node.get_clock().now().nanoseconds)
        r.path_pub.publish(xy_to_path(np.array([[0.0, 0.0], [0.4, 0.0]]), 'odom',
                                      goal.stamp_ns))
        r.spin_until(lambda: False, 1.0)
        assert not r.joints, 'no plan before the goal is listed as accepted'
        r.publish_status()
        assert r.spin_until(lambda: bool(r.joints), 20.0), 'planned once the status came'
        # a path the generator refuses: the refusal is the goal's abort, with the reason
        bad = r.publish_goal([[0.0, 0.0], [0.5, 0.0]], frame='map')
        assert r.spin_until(lambda: any(g == bad.goal_id and e is GoalEvent.ABORTED
                                        for g, e, _ in r.events), 20.0), r.events
        reason = next(w for g, e, w in r.events if g == bad.goal_id and e is GoalEvent.ABORTED)
        assert reason.startswith('contact path rejected:'), reason
    finally:
        r.close()


SHIPPED = ['--ros-args', '--params-file', str(CONFIG)]


def test_a_new_goal_takes_over_within_one_swing_with_the_shipped_configuration(ros_context):
    """
    A new goal takes over within replan_margin_s + limits.max_duration_s.

    Preemption bound (docs/operation.md, "Preemption"): a 20 m segment is rolled as swings
    of at most limits.max_duration_s, each ending at rest; a new contact path sent mid-swing
    takes over at the first rest point at least replan_margin_s ahead, so at most
    replan_margin_s + limits.max_duration_s after the new plan is stamped.
    """
    r = Rig(ros_context, cli_args=SHIPPED)
    try:
        cfg, limits = r.node._cfg.value, r.node._limits.value
        assert limits.max_duration_s > 0.0, 'the shipped configuration bounds every swing'
        bound_ns = int((cfg.replan_margin_s + limits.max_duration_s) * 1e9)
        old, old_start = r.send([[0.0, 0.0], [20.0, 0.0]])
        plan = r.node._schedule.pieces[0][1]
        assert plan.n_segments == 1 and plan.n_swings > 1
        assert max(p.duration for p in plan.plans) <= limits.max_duration_s + 1e-9
        # mid-swing: 1.5 s into the first swing of ~3.8 s
        moving_at = old_start + int((cfg.start_delay_s + 1.5) * 1e9)
        r.spin_until(lambda: r.node.get_clock().now().nanoseconds > moving_at, 10.0)
        new, new_start = r.send([[0.0, 0.0], [1.0, 0.5]])
        assert r.node._counts['replans'] == 1
        cut_ns = r.node._schedule.pieces[-1][0]
        assert new_start <= cut_ns <= new_start + bound_ns, (
            f'the new plan takes over {(cut_ns - new_start) / 1e9:.2f} s after it was made, '
            f'beyond the bound of {bound_ns / 1e9:.2f} s')
        rest = r.node._schedule.sample_at(cut_ns)          # the analytic plan
        assert np.linalg.norm(rest.omega) < 1e-9 and np.linalg.norm(rest.q_dot) < 1e-9, \
            'it takes over at rest (a swing end)'
        assert 0.0 < rest.position[0] < 20.0, 'inside the old segment, not at its end'
        at_cut = new.sample((cut_ns - new_start) / 1e9)   # the published messages
        np.testing.assert_allclose(at_cut.position, old.sample((cut_ns - old_start) / 1e9)
                                   .position, atol=1e-5, err_msg='no jump at the takeover')
        np.testing.assert_allclose(new.sample(new.duration).position, [1.0, 0.5], atol=1e-6)
    finally:
        r.close()


def test_a_500_m_contact_path_is_refused_at_once_and_the_next_is_served(ros_context):
    """The campaign's 80 s plan: 500 m cannot be rolled in 32 swings of at most 4 s."""
    r = Rig(ros_context, cli_args=SHIPPED)
    try:
        n_events = len(r.events)
        status = r.send([[0.0, 0.0], [500.0, 0.0]], expect_plan=False)
        assert _level(status) == ERROR and 'cannot be planned within 32 swing(s) of maximum ' \
            'duration 4 s' in status.message, status.message
        assert r.spin_until(lambda: any(e is GoalEvent.ABORTED for _, e, _ in
                                        r.events[n_events:]), 10.0), r.events
        traj, _ = r.send([[0.0, 0.0], [0.5, 0.0]])
        np.testing.assert_allclose(traj.sample(traj.duration).position, [0.5, 0.0], atol=1e-6)
    finally:
        r.close()


def test_planning_stops_within_its_budget_and_the_next_path_is_served(ros_context,
                                                                      monkeypatch):
    """planning_budget_s bounds a 1000-vertex path (simulated clock: 0.25 s per look)."""
    r = Rig(ros_context, overrides=[Parameter('planning_budget_s', value=1.0)])
    try:
        looks = []

        def clock():
            # the first look starts the budget, one per segment (and zigzag) after it:
            # the 6th is past 1 s
            looks.append(1)
            return 0.25 * len(looks)

        monkeypatch.setattr(tgn, '_wall_s', clock)
        k = np.arange(1, 1001)
        zigzag = np.vstack([[0.0, 0.0], np.stack([0.3 * k, 0.3 * (k % 2)], axis=1)])
        n_events = len(r.events)
        status = r.send(zigzag, expect_plan=False)
        assert _level(status) == ERROR, status.message
        assert re.search(r'planning_budget_s = 1 s: time budget used up: [1-4] of 1000 '
                         r'segment\(s\) planned', status.message), status.message
        assert len(looks) == 6, 'the planner stopped at the first look past the budget'
        assert r.spin_until(lambda: any(e is GoalEvent.ABORTED for _, e, _ in
                                        r.events[n_events:]), 10.0)
        monkeypatch.setattr(tgn, '_wall_s', time.monotonic)
        traj, _ = r.send([[0.0, 0.0], [0.5, 0.0]])
        np.testing.assert_allclose(traj.sample(traj.duration).position, [0.5, 0.0], atol=1e-6)
    finally:
        r.close()


# --- mode: continuous (issue 16) ----------------------------------------------------------

_CONTINUOUS = Parameter('mode', value='continuous')


def _shipped_limits():
    """Return the plan limits, gimbal and continuous options of the shipped config."""
    body = yaml.safe_load(CONFIG.read_text())['/**/trajectory_generator']['ros__parameters']
    return (PlanLimits(**body['limits']), ReferenceOptions(**body['reference']),
            ContinuousOptions(**body['continuous']))


def test_continuous_mode_rolls_a_dense_path_without_stopping(ros_context):
    r = Rig(ros_context, cli_args=['--ros-args', '--params-file', str(CONFIG)],
            overrides=[_CONTINUOUS])
    try:
        pts = np.vstack([[0.0, 0.0], quarter_circle_line()])
        traj, start_ns = r.send(pts)
        delay = r.node._cfg.value.start_delay_s
        limits, reference, options = _shipped_limits()
        # pose 0 is where the path was made; goal points within start_tolerance_m of the
        # robot are dropped (the first one here, 0.9 cm away), as for every contact path
        vertices, dropped = contact_path([0.0, 0.0], pts[1:], PathLimits())
        assert dropped == 1
        expected = plan_continuous(SphereState(), vertices[1:], SphereParams(),
                                   limits, options, reference)
        # The message's samples are the in-process plan's (after the start delay).
        ts = np.linspace(0.0, expected.duration, 400)
        got = traj.sample_many(ts + delay)
        want = expected.sample_many(ts)
        assert np.abs(got.position - want.position).max() < 1e-9
        assert np.abs(got.q - want.q).max() < 1e-9
        assert np.abs(got.tau_ff - want.tau_ff).max() < 1e-9
        np.testing.assert_allclose(traj.sample(traj.duration).position, pts[-1], atol=1e-6)
        # Never stopping in between: the speed stays up away from the ends.
        inner = np.linspace(delay + expected.motion_start_s + 1.0,
                            delay + expected.motion_start_s + expected.info.motion_s - 1.0,
                            300)
        speed = np.hypot(*traj.sample_many(inner).omega[:, :2].T) * R
        assert speed.min() > 0.1, f'the continuous plan slows to {speed.min():.3f} m/s'
        assert r.node._status.level == OK and 'continuous' in r.node._status.message, \
            r.node._status.message
        assert float(np.abs(got.residual).max()) < 1e-5, \
            'the shell rows of the full model hold along the published reference'
    finally:
        r.close()


def test_continuous_mode_refuses_a_curve_too_tight_and_keeps_the_last_plan(ros_context):
    r = Rig(ros_context, overrides=[_CONTINUOUS])
    try:
        r.send(np.vstack([[0.0, 0.0], quarter_circle_line()]))
        good = r.joints[-1]
        # a dense path with a sharp corner: smoothed within 1 cm it turns on about 2 cm
        corner = np.vstack([np.column_stack([np.linspace(0.0, 0.5, 51), np.zeros(51)]),
                            np.column_stack([np.full(50, 0.5), np.linspace(0.01, 0.5, 50)])])
        status = r.send(corner, expect_plan=False)
        assert _level(status) == ERROR and 'min_turn_radius_m' in status.message, \
            status.message
        assert r.joints[-1] is good, 'the last good plan stays published'
    finally:
        r.close()


def test_the_mode_parameter_takes_the_two_modes_only(ros_context):
    r = Rig(ros_context)
    try:
        assert r.node._cfg.value.mode == 'polyline', 'polyline is the default'
        res = r.node.set_parameters([Parameter('mode', value='zigzag')])[0]
        assert not res.successful and r.node._cfg.value.mode == 'polyline'
        res = r.node.set_parameters([_CONTINUOUS])[0]
        assert res.successful and r.node._cfg.value.mode == 'continuous'
    finally:
        r.close()


def _frozen_clock(rig):
    """Hold the generator's clock still; return a function that sets it, in ns."""
    now = [rig.node.get_clock().now().nanoseconds]
    rig.node._now_ns = lambda: now[0]

    def set_to(t_ns):
        now[0] = int(t_ns)
    return set_to


def _plan_start_ns(rig):
    """Return when the plan running starts moving the robot (its first piece's start) [ns]."""
    return rig.node._schedule.pieces[0][0]


def test_continuous_mode_splices_a_new_path_on_while_moving_without_a_stop(ros_context):
    r = Rig(ros_context, cli_args=['--ros-args', '--params-file', str(CONFIG)],
            overrides=[_CONTINUOUS])
    try:
        set_clock = _frozen_clock(r)  # the splice falls where the test says, whatever the load
        old, old_start = r.send(np.vstack([[0.0, 0.0], quarter_circle_line()]))
        # 1.5 s into the plan (0.5 s of pre-actuation, 1 s of rolling the arc): the splice
        # is replan_margin_s later, 1.8 s into it
        set_clock(_plan_start_ns(r) + 1.5e9)
        # the robot is early on the arc (heading about 20 deg): a gentler left turn
        goal = np.array([1.4, 1.0])
        new, new_start = r.send([[0.0, 0.0], [1.0, 0.8], goal])
        assert r.node._counts['replans'] == 1
        assert 'spliced on while moving, without a stop' in r.node._status.message, \
            r.node._status.message
        # the new message repeats the old plan up to the splice, then rolls on to the goal
        cut_s = (r.node._schedule.pieces[-1][0] - new_start) / 1e9
        assert cut_s == pytest.approx(r.node._cfg.value.replan_margin_s, abs=1e-9), \
            'the splice is replan_margin_s ahead'
        ts = np.arange(0.0, cut_s, 0.01)
        a = old.sample_many(ts + (new_start - old_start) / 1e9)
        b = new.sample_many(ts)
        assert np.abs(a.position - b.position).max() < 1e-9, 'the motion under way is kept'
        np.testing.assert_allclose(new.sample(new.duration).position, goal, atol=1e-6)
        # moving all the way from the old plan's start of motion to the end of the new one
        A = new.arrays
        speed = np.hypot(*A.omega[:, :2].T) * R
        moving = np.flatnonzero(speed > 1e-3)
        assert moving[0] < np.searchsorted(A.t, cut_s) < moving[-1]
        inner = speed[moving[0] + 100:moving[-1] - 100]
        assert inner.min() > 0.05, f'the robot slows to {inner.min():.3f} m/s'
        # no jump at the splice: the torques change there as little as anywhere else
        k = int(np.searchsorted(A.t, cut_s))
        step = np.abs(np.diff(A.tau_ff, axis=0)).max(axis=1)
        near = step[k - 3:k + 3].max()
        assert near < 2e-3 and near <= np.median(step[moving[0]:moving[-1]]) * 10.0, \
            f'torque step {near:.2g} N m per sample at the splice'
    finally:
        r.close()


def test_continuous_mode_stops_on_the_way_when_a_new_path_cannot_be_joined_while_moving(
        ros_context):
    r = Rig(ros_context, cli_args=['--ros-args', '--params-file', str(CONFIG)],
            overrides=[_CONTINUOUS])
    try:
        set_clock = _frozen_clock(r)
        old, old_start = r.send(np.vstack([[0.0, 0.0], quarter_circle_line()]))
        set_clock(_plan_start_ns(r) + 0.85e9)    # the splice 1.15 s into the plan
        goal = np.array([-0.5, 0.0])          # behind the robot: no merge while moving
        new, new_start = r.send([[0.0, 0.0], goal])
        assert 'after a stop on the current curve' in r.node._status.message, \
            r.node._status.message
        starts = [s for s, _ in r.node._schedule.pieces]
        assert len(starts) == 3, 'the old plan, the stop, the new path from rest'
        A = new.arrays
        speed = np.hypot(*A.omega[:, :2].T) * R
        stop_s = (starts[2] - new_start) / 1e9
        k = int(np.searchsorted(A.t, stop_s))
        assert speed[k] < 1e-6, 'at rest where the new path starts'
        stopped = new.sample(stop_s).position
        assert np.min(np.hypot(*(old.sample_many(A.t).position - stopped).T)) < 1e-3, \
            'the robot stops on its current curve'
        np.testing.assert_allclose(new.sample(new.duration).position, goal, atol=1e-6)
        before = np.arange(0.0, (starts[1] - new_start) / 1e9, 0.01)
        assert np.abs(old.sample_many(before + (new_start - old_start) / 1e9).position
                      - new.sample_many(before).position).max() < 1e-9
    finally:
        r.close()
