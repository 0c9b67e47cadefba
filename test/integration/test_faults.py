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
Fault injection through the real executables, mid-motion (issue 12, item 6).

One lockstep stack (plant_sim the clock; no recorder: its SIGKILL has its own tests) serves
the faults in order, each from where the one before left the robot:

* trajectory_generator SIGKILLed and restarted while the robot rolls;
* path_input SIGKILLed and restarted while the robot rolls, then a new goal;
* a goal flood: eight goals back to back;
* the ``stop`` service mid-swing, then a new goal;
* plant_sim SIGKILLed mid-motion (a dead clock), then restarted at its initial pose (a reboot).

Each asserts that the robot never moves without a goal (displacement bounds on the stack's
clock), that every goal gets a status, and that the diagnostics report the fault. Lockstep:
each plant step waits for the command of the step before, so what the robot does is the
sampled-data loop whatever the machine load; every wait is on a condition, and spans are
measured on the stack's clock (odom stamps).
"""

import math
import os

import pytest

from ros_sphere_robot.adapters.diagnostics import ERROR
from ros_sphere_robot.core.braking import BrakeLimits
from ros_sphere_robot.tools.run_stack import Monitor, Stack

pytestmark = pytest.mark.integration
NS = f'it_faults_{os.getpid()}'
RTF = 2.0             # an upper bound: lockstep makes the loop exact at any factor
TOL_M = 0.03          # at the goal (accuracy is test_stack's and test_pose_goals' business)
HOLD_M = 0.01         # the robot at rest moves less than this without a goal [m]
REST_MPS = 0.01
WALL_CAP_S = 600.0    # only a stack that stopped altogether gets there
GOAL_S = 60.0         # [s of the stack's clock]: a goal of under a metre and its plan
# action_msgs/GoalStatus
ACCEPTED, EXECUTING, SUCCEEDED, CANCELED, ABORTED = 1, 2, 4, 5, 6


@pytest.fixture(scope='module')
def rig(tmp_path_factory):
    base = tmp_path_factory.mktemp('faults')
    stack = Stack(NS, base / 'logs', record=False, real_time_factor=RTF, lockstep=True,
                  executables=('plant_sim', 'fat_controller', 'trajectory_generator',
                               'path_input'),
                  node_args={'plant_sim': ['-p', 'lockstep_timeout_s:=10.0']})
    monitor = None
    try:
        stack.start()
        monitor = Monitor(NS, name='it_faults_monitor')
        assert monitor.wait_ready(2, WALL_CAP_S, stack), 'stack not up' + stack.log_tails(20)
        yield stack, monitor
    finally:
        if monitor is not None:
            monitor.close()
        stack.stop()


def _on_clock(monitor, stack, cond, sim_s):
    """Spin until ``cond()``, a death, or ``sim_s`` of the stack's clock; return ``cond()``."""
    ok = monitor.spin_on_stack_clock(cond, sim_s, stack, WALL_CAP_S)
    assert not stack.dead(), f'a process died: {stack.dead()}' + stack.log_tails(25)
    return ok


def _plans(monitor):
    return sum(1 for p in monitor.plans if p.points)


def _moving(monitor, speed_mps=0.05):
    return bool(monitor.odom) and monitor.odom[-1][4] > speed_mps


def _displacement(monitor, since_index):
    x0, y0 = monitor.odom[since_index][1], monitor.odom[since_index][2]
    return max(math.hypot(o[1] - x0, o[2] - y0) for o in monitor.odom[since_index:])


def _stays(monitor, stack, sim_s=3.0):
    """Return how far the robot moved over the next ``sim_s`` of the stack's clock [m]."""
    start = len(monitor.odom) - 1
    t0 = monitor.odom_stamps[-1]
    _on_clock(monitor, stack, lambda: monitor.odom_stamps[-1] >= t0 + sim_s, 2 * sim_s)
    return _displacement(monitor, start)


def _subscribed(monitor, topic, node):
    infos = monitor.node.get_subscriptions_info_by_topic(f'/{NS}/{topic}')
    return any(i.node_name == node for i in infos)


def _goal(monitor, stack, goal, what):
    """Deliver a straight goal path from the robot to ``goal``; return its goal stamp."""
    x0, y0 = monitor.position()
    n = len(monitor.contact_paths)
    assert monitor.deliver(lambda: monitor.send_path([(x0, y0), goal])), \
        f'path_input did not answer {what}' + stack.log_tails(20)
    assert _on_clock(monitor, stack, lambda: len(monitor.contact_paths) > n, 10.0)
    stamp = monitor.contact_paths[-1].header.stamp
    return stamp.sec * 1_000_000_000 + stamp.nanosec


def _reach(monitor, stack, goal, what):
    since = monitor.odom[-1][0]
    assert _on_clock(monitor, stack, lambda: monitor.at_goal(goal, TOL_M, REST_MPS, 0.5, since),
                     GOAL_S), (f'{what}: not at rest at {goal}: {monitor.summary(goal, since)}'
                               + stack.log_tails(20))


def test_a_generator_killed_mid_motion_leaves_the_plan_to_run_to_its_end(rig):
    stack, monitor = rig
    x0, y0 = monitor.position()
    goal = (x0 + 0.6, y0)
    n_plans = _plans(monitor)
    stamp = _goal(monitor, stack, goal, 'the goal')
    assert _on_clock(monitor, stack, lambda: _moving(monitor), GOAL_S), 'it never rolled'
    log = stack.restart('trajectory_generator')
    # the controller tracks the plan it has; the plan ends at rest at the goal
    _reach(monitor, stack, goal, 'after the generator was killed')
    assert _on_clock(monitor, stack, lambda: _subscribed(monitor, 'contact_path',
                                                         'trajectory_generator'), GOAL_S)
    assert _on_clock(monitor, stack, lambda: 'trajectory_generator ready' in
                     log.read_text(errors='replace'), GOAL_S)
    moved = _stays(monitor, stack)
    assert moved < HOLD_M, f'the robot moved {moved:.3f} m after the generator restarted'
    # the restarted generator read the latched contact path of an executing goal: not again
    assert _plans(monitor) == n_plans + 1, 'no second plan of the same goal'
    assert monitor.goal_statuses().get(stamp) in (EXECUTING, SUCCEEDED), \
        monitor.goal_statuses()


def test_path_input_killed_mid_motion_then_a_new_goal_is_served(rig):
    stack, monitor = rig
    x0, y0 = monitor.position()
    goal = (x0 - 0.4, y0 + 0.2)
    _goal(monitor, stack, goal, 'the goal')
    assert _on_clock(monitor, stack, lambda: _moving(monitor), GOAL_S), 'it never rolled'
    stack.restart('path_input')
    _reach(monitor, stack, goal, 'after path_input was killed')
    assert monitor.spin_until(lambda: _subscribed(monitor, 'goal_path', 'path_input'),
                              WALL_CAP_S), 'path_input did not come back'
    moved = _stays(monitor, stack)
    assert moved < HOLD_M, f'the robot moved {moved:.3f} m after path_input restarted'
    # a goal to the restarted path_input: answered (deliver), planned and reached
    x1, y1 = monitor.position()
    goal = (x1 + 0.3, y1 - 0.3)
    stamp = _goal(monitor, stack, goal, 'the goal after the restart')
    _reach(monitor, stack, goal, 'the goal after the restart')
    assert _on_clock(monitor, stack, lambda: monitor.goal_statuses().get(stamp) == SUCCEEDED,
                     10.0), monitor.goal_statuses()


def test_a_goal_flood_ends_at_the_last_goal_and_every_goal_gets_a_status(rig):
    """Eight goals back to back (path_input's queue is 10 deep): the last one wins, all end."""
    stack, monitor = rig
    x0, y0 = monitor.position()
    before = set(monitor.goal_statuses())
    goals = [(x0 + 0.05 * k, y0 + 0.3) for k in range(1, 9)]
    for goal in goals:
        monitor.send_path([(x0, y0), goal])
    last = goals[-1]
    _reach(monitor, stack, last, 'the last goal of the flood')

    def settled():
        new = {s: v for s, v in monitor.goal_statuses().items() if s not in before}
        return len(new) == len(goals) and max(new.items())[1] == SUCCEEDED
    assert _on_clock(monitor, stack, settled, 10.0), monitor.goal_statuses()
    new = sorted((s, v) for s, v in monitor.goal_statuses().items() if s not in before)
    # each earlier goal ended: superseded once accepted (CANCELED), or replaced while it
    # waited for the robot's position (rejected: ABORTED; docs/operation.md, "Goal lifecycle")
    assert all(v in (CANCELED, ABORTED) for _, v in new[:-1]), f'each earlier goal ended: {new}'
    moved = _stays(monitor, stack)
    assert moved < HOLD_M, f'the robot moved {moved:.3f} m after the flood'


def test_the_stop_service_mid_swing_brakes_to_rest_and_a_new_goal_releases_it(rig):
    from std_srvs.srv import Trigger
    stack, monitor = rig
    x0, y0 = monitor.position()
    goal = (x0, y0 - 0.8)
    stamp = _goal(monitor, stack, goal, 'the goal')
    assert _on_clock(monitor, stack, lambda: _moving(monitor, 0.15), GOAL_S), \
        'it never rolled at 0.15 m/s'
    client = monitor.node.create_client(Trigger, 'stop')
    assert client.wait_for_service(timeout_sec=30.0), 'no stop service'
    future = client.call_async(Trigger.Request())
    assert monitor.spin_until(future.done, 30.0) and future.result().success, \
        future.result()
    # the answer comes once the controller has taken the request: it brakes from about here
    since, xs, ys, _, v0 = monitor.odom[-1]
    brake = BrakeLimits()
    # the planned brake's bound from a steady speed v0 (docs/operation.md, "Faults"), plus
    # 5 cm: a stop mid-swing starts with the pendulum leaning, the monitor is a step behind
    bound = v0 ** 2 / (2 * brake.max_deceleration_mps2) + 3 * v0 / brake.response_rate + 0.05
    assert _on_clock(monitor, stack, lambda: monitor.at_goal(
        (xs, ys), bound, REST_MPS, 0.5, since), GOAL_S), \
        f'not at rest within {bound:.3f} m of where the stop was asked' + stack.log_tails(20)
    assert _on_clock(monitor, stack, lambda: monitor.goal_statuses().get(stamp) == CANCELED,
                     10.0), monitor.goal_statuses()
    moved = _stays(monitor, stack)
    assert moved < HOLD_M, f'the robot moved {moved:.3f} m after the stop'
    x1, y1 = monitor.position()
    goal = (x1 + 0.3, y1)
    stamp = _goal(monitor, stack, goal, 'the goal after the stop')
    _reach(monitor, stack, goal, 'the goal after the stop')
    assert _on_clock(monitor, stack, lambda: monitor.goal_statuses().get(stamp) == SUCCEEDED,
                     10.0), f'the goal after the stop never succeeded: {monitor.goal_statuses()}'


def test_a_plant_killed_mid_motion_is_reported_and_its_reboot_moves_nothing(rig):
    """
    The plant dies while the robot rolls and reboots at its initial pose, its clock at 0.

    Before issue 12 the controller drove the rebooted robot with the old plan (1.5 m of motion
    without a goal). Now every node reports the dead clock, the controller finds the state
    discontinuity (time and position jump back), drops the plan and holds; the goal is
    aborted, nothing is planned, and the next goal is served from where the robot is.
    """
    stack, monitor = rig
    nodes = ('fat_controller', 'trajectory_generator', 'path_input')
    x0, y0 = monitor.position()
    stamp = _goal(monitor, stack, (x0 - 0.6, y0), 'the goal')
    assert _on_clock(monitor, stack, lambda: _moving(monitor, 0.1), GOAL_S), 'it never rolled'
    proc = stack.procs['plant_sim']
    proc.kill()
    proc.wait(30.0)
    n0 = len(monitor.diag_log)

    def reported(node):
        return any(s.name.startswith(f'/{NS}/{node}') and 'clock stopped' in s.message
                   and int.from_bytes(s.level, 'little') == ERROR
                   for s in monitor.diag_log[n0:])
    # the clock is dead: every node reports it on wall time
    assert monitor.spin_until(lambda: all(reported(n) for n in nodes), 60.0), \
        [n for n in nodes if not reported(n)]
    # the plant reboots at its initial pose with its clock at 0
    n_odom = len(monitor.odom)
    n_plans = _plans(monitor)
    stack.restart('plant_sim')
    assert monitor.spin_until(lambda: len(monitor.odom) > n_odom, WALL_CAP_S), \
        'the rebooted plant publishes no state' + stack.log_tails(20)
    moved = _stays(monitor, stack, 5.0)
    assert moved < HOLD_M, f'the rebooted robot moved {moved:.3f} m without a goal'
    assert _plans(monitor) == n_plans, 'nothing is planned for the rebooted robot'
    assert monitor.goal_statuses().get(stamp) == ABORTED, monitor.goal_statuses()
    # and a new goal is served from where it is
    x1, y1 = monitor.position()
    goal = (x1 + 0.3, y1 + 0.2)
    stamp = _goal(monitor, stack, goal, 'the goal after the reboot')
    _reach(monitor, stack, goal, 'the goal after the reboot')
    assert _on_clock(monitor, stack, lambda: monitor.goal_statuses().get(stamp) == SUCCEEDED,
                     10.0), monitor.goal_statuses()
