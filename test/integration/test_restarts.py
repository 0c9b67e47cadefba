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
Restarts after a goal was reached (issue 12): latched work is never executed again.

One lockstep stack (plant the clock) reaches a goal; then trajectory_generator is killed with
SIGKILL and restarted (it reads the latched finished plan), then trajectory_generator
likewise (it reads the latched contact path and goal status again). Each time the robot must stay
where it is and the goal's status stay succeeded. Every wait is on a condition with a generous
timeout; time spans are measured on the stack's clock (odom stamps). While the controller runs,
the plant reports no lockstep timeout (issue 13): every step took the command computed from the
state before, so the run is the sampled-data loop whatever the load.
"""

import math
import os

import pytest

from ros_sphere_robot.tools.run_stack import Monitor, Stack

pytestmark = pytest.mark.integration
NS = f'it_restart_{os.getpid()}'
RTF = 0.5
TIMEOUT_S = 120.0
SUCCEEDED = 4
HOLD_M = 0.01         # the robot at rest may not move more than this after a restart [m]


@pytest.fixture(scope='module')
def rig(tmp_path_factory):
    base = tmp_path_factory.mktemp('restart')
    stack = Stack(NS, base / 'logs', record=False, real_time_factor=RTF, lockstep=True)
    monitor = None
    try:
        stack.start()
        monitor = Monitor(NS, name='it_restart_monitor')
        # Monitor.wait_ready looks for fat_controller on odom, which its polled reader now
        # takes under another node name: wait for each node's own input here instead.
        assert monitor.spin_until(lambda: bool(stack.dead()) or (
            bool(monitor.odom) and _subscribed(monitor, 'goal_path', 'path_input')
            and _subscribed(monitor, 'contact_path', 'trajectory_generator')
            and _subscribed(monitor, 'joint_states', 'fat_controller')), TIMEOUT_S) \
            and not stack.dead(), f'stack not up: {stack.dead()}'
        yield stack, monitor
    finally:
        if monitor is not None:
            monitor.close()
        stack.stop()


def _sim_span(monitor, seconds):
    """Wait until the stack's clock has advanced by ``seconds``; return the odom index then."""
    t0 = monitor.odom_stamps[-1]
    assert monitor.spin_until(lambda: monitor.odom_stamps[-1] >= t0 + seconds,
                              TIMEOUT_S), 'the stack clock stopped'
    return len(monitor.odom)


def _displacement(monitor, since_index):
    x0, y0 = monitor.odom[since_index][1], monitor.odom[since_index][2]
    return max(math.hypot(o[1] - x0, o[2] - y0) for o in monitor.odom[since_index:])


def _subscribed(monitor, topic, node):
    infos = monitor.node.get_subscriptions_info_by_topic(f'/{NS}/{topic}')
    return any(i.node_name == node for i in infos)


def test_goal_is_reached_and_succeeds(rig):
    stack, monitor = rig
    x0, y0 = monitor.position()
    goal = (x0 + 0.5, y0)
    timeouts = monitor.lockstep_timeouts(timeout_s=TIMEOUT_S)
    assert monitor.deliver(lambda: monitor.send_path([(x0, y0), goal])), 'goal not answered'
    assert monitor.spin_until(lambda: bool(monitor.contact_paths), TIMEOUT_S)
    stamp = monitor.contact_paths[-1].header.stamp
    monitor.goal_stamp_ns = stamp.sec * 1_000_000_000 + stamp.nanosec
    assert monitor.spin_until(
        lambda: monitor.goal_statuses().get(monitor.goal_stamp_ns) == SUCCEEDED, TIMEOUT_S), \
        f'goal never succeeded: {stack.log_tail("trajectory_generator")}'
    since = monitor.odom[-1][0]
    assert monitor.spin_until(lambda: monitor.at_goal(goal, 0.03, 0.01, 0.5, since),
                              TIMEOUT_S), 'not at rest at the goal'
    assert monitor.lockstep_timeouts(timeout_s=TIMEOUT_S) == timeouts, \
        'every plant step waited for its command: the loop ran as the sampled-data loop'


def test_a_restarted_controller_holds_after_a_finished_plan(rig):
    stack, monitor = rig
    start = len(monitor.odom) - 1
    log = stack.restart('fat_controller')
    assert monitor.spin_until(lambda: _subscribed(monitor, 'planned_trajectory',
                                                  'fat_controller'), TIMEOUT_S)
    # it read the generator's latched plan, which ended long ago, and holds instead (on
    # simulated time its first update may come before its clock: then the plan's start is
    # what it compares with the robot, 0.5 m away; either rule refuses it)
    n_odom = len(monitor.odom)
    assert monitor.spin_until(lambda: log.is_file() and 'planned trajectory not executed' in
                              log.read_text(errors='replace'), TIMEOUT_S), (
        f'no report of the finished plan; odom since the restart: {len(monitor.odom) - n_odom}'
        f'\n--- restarted controller ---\n{log.read_text(errors="replace")[-3000:]}'
        f'\n--- plant ---\n{stack.log_tail("plant_sim")}')
    n_effort = len(monitor.effort)
    assert monitor.spin_until(lambda: len(monitor.effort) > n_effort + 200, TIMEOUT_S), \
        'the restarted controller does not command'
    _sim_span(monitor, 3.0)
    moved = _displacement(monitor, start)
    assert moved < HOLD_M, f'the robot moved {moved:.3f} m after the controller restarted'
    assert monitor.goal_statuses().get(monitor.goal_stamp_ns) == SUCCEEDED
    assert not stack.dead()


def test_a_restarted_generator_does_not_replan_the_reached_goal(rig):
    stack, monitor = rig
    n_plans = sum(1 for p in monitor.plans if p.points)
    timeouts = monitor.lockstep_timeouts(timeout_s=TIMEOUT_S)
    start = len(monitor.odom) - 1
    stack.restart('trajectory_generator')
    assert monitor.spin_until(
        lambda: _subscribed(monitor, 'contact_path', 'trajectory_generator')
        and _subscribed(monitor, 'goal_status', 'trajectory_generator'), TIMEOUT_S)
    # its diagnostics say it read the latched contact path and did not plan it
    assert monitor.spin_until(lambda: any(
        'trajectory_generator' in s.name and any(
            kv.key == 'stale_contact_paths' and kv.value == '1' for kv in s.values)
        for s in monitor.diag_log[-20:]), TIMEOUT_S), 'the restarted generator never reported'
    _sim_span(monitor, 3.0)
    moved = _displacement(monitor, start)
    assert moved < HOLD_M, f'the robot moved {moved:.3f} m without a goal after the restart'
    # (an empty plan, which cancels, may come: the controller's latched control_mode history)
    assert sum(1 for p in monitor.plans if p.points) == n_plans, \
        'no plan may be published for an ended goal'
    assert monitor.goal_statuses().get(monitor.goal_stamp_ns) == SUCCEEDED
    assert not stack.dead()
    assert monitor.lockstep_timeouts(timeout_s=TIMEOUT_S) == timeouts, \
        'the controller kept answering every step while the generator restarted'
