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
The continuous mode through the whole stack, in lockstep (issue 16).

One stack (the stack's processes, ``mode: continuous`` in path_input and the trajectory
generator) rolls the three measured paths of ``tools/curve_paths.py`` in turn, each from
wherever the one before left the robot: a quarter circle of radius 0.5 m then 1 m straight,
a 2 m figure-eight, and a 200-pose Nav2-like path around a corner. Each path is turned to
start across the shell's axle (the gimbal's first axis), as a caller would: a path that
starts along it is refused (test/core/reference/test_continuous.py).

Then a new path while the robot rolls a straight one: spliced on, no stop (the last test).

Targets, each asserted: one plan, never stopping in between (measured centre speed above
0.05 m/s from 1 s after the motion starts to 1 s before it ends), the largest distance from
the published reference at most 2 cm, the final error at most 5 mm, and at least 30 % less
time to the goal than the polyline mode on the same path with the same limits (its plan made
in-process from path_input's simplified contact path; the lockstep loop is the in-process loop,
test_stack.py). Lockstep: the accuracy holds whatever the load; no lockstep timeout may occur.
"""

import math
import os

import numpy as np
import pytest

from ros_sphere_robot.adapters.trajectory import messages_to_trajectory
from ros_sphere_robot.core.model import SphereParams, SphereState
from ros_sphere_robot.core.paths import PathLimits, prepare_path
from ros_sphere_robot.core.planner import PlanLimits
from ros_sphere_robot.core.reference import plan_polyline, ReferenceOptions
from ros_sphere_robot.tools.curve_paths import PATHS
from ros_sphere_robot.tools.run_stack import Monitor, Stack
import yaml

pytestmark = pytest.mark.integration
NS = f'it_continuous_{os.getpid()}'
_RTF = os.environ.get('RSR_TEST_RTF', '0.5')
RTF = None if _RTF == 'wall' else float(_RTF)
WALL_CAP_S = 900.0      # only a stack that stopped altogether waits this long
FINAL_M = 0.005         # final error target [m]
TRACK_M = 0.02          # largest tracking error target [m]
MOVING_MPS = 0.05       # "never stopping" [m/s]
CONFIG = os.path.join(os.path.dirname(__file__), '..', '..', 'config')


def _config(name):
    with open(os.path.join(CONFIG, f'{name}.yaml')) as f:
        return yaml.safe_load(f)[f'/**/{name}']['ros__parameters']


@pytest.fixture(scope='module')
def rig(tmp_path_factory):
    base = tmp_path_factory.mktemp('continuous')
    params = base / 'continuous.yaml'
    params.write_text(yaml.safe_dump({
        f'/**/{node}': {'ros__parameters': {'mode': 'continuous'}}
        for node in ('path_input', 'trajectory_generator')}))
    stack = Stack(NS, base / 'logs', record=False, params_files=[params],
                  real_time_factor=RTF, lockstep=True)
    monitor = None
    try:
        stack.start()
        monitor = Monitor(NS, name='it_continuous_monitor')
        from trajectory_msgs.msg import MultiDOFJointTrajectory
        from ros_sphere_robot.adapters.qos import LATCHED_QOS
        monitor.shell_plans = []
        monitor.node.create_subscription(MultiDOFJointTrajectory, 'planned_shell_trajectory',
                                         monitor.shell_plans.append, LATCHED_QOS)
        assert monitor.wait_ready(2, WALL_CAP_S, stack), \
            'stack did not come up: ' + str(stack.dead()) + stack.log_tails()
        yield stack, monitor
    finally:
        if monitor is not None:
            monitor.close()
        stack.stop()


def _stamp_ns(msg):
    return msg.header.stamp.sec * 10**9 + msg.header.stamp.nanosec


def _across_the_axle(quaternion):
    """Return the unit direction whose rolling axis is the shell's gimbal axis (shell y)."""
    x, y, z, w = quaternion
    # second column of the rotation matrix: the shell's y axis in floor axes
    e1 = np.array([2 * (x * y - w * z), 1 - 2 * (x * x + z * z)])
    e1 /= np.linalg.norm(e1)
    return np.array([e1[1], -e1[0]])


def _polyline_duration(points):
    """In-process plan of the polyline mode on the same path, as the stack would make it."""
    pi = _config('path_input')
    tg = _config('trajectory_generator')
    prepared = prepare_path(points[0], points, PathLimits(**pi['limits']))
    plan = plan_polyline(SphereState.at_rest(*points[0]), prepared.vertices[1:],
                         SphereParams(**tg['robot']), PlanLimits(**tg['limits']),
                         ReferenceOptions(**tg['reference']))
    return plan.duration


def _follow(monitor, stack, n_plans, n_shell, goal, since, what):
    """Wait for the new plan and for the robot at rest at its goal; return it and its stamp."""
    planned = monitor.spin_on_stack_clock(
        lambda: len(monitor.plans) > n_plans and len(monitor.shell_plans) > n_shell, 10.0,
        stack, WALL_CAP_S)
    assert planned, f'{what}: no plan' + stack.log_tails()
    plan, shell = monitor.plans[-1], monitor.shell_plans[-1]
    reference, _ = messages_to_trajectory(plan, shell)
    t0 = _stamp_ns(plan) * 1e-9
    # (the figure-eight ends where it starts: at the goal only once the plan has run)
    ok = monitor.spin_on_stack_clock(
        lambda: monitor.odom_stamps[-1] > t0 + reference.duration
        and monitor.at_goal(goal, FINAL_M, 0.01, 0.5, since), reference.duration + 10.0,
        stack, WALL_CAP_S)
    assert not stack.dead(), f'a process died: {stack.dead()}' + stack.log_tails()
    assert ok, f'{what}: not at rest within {FINAL_M} m of the goal' + stack.log_tails()
    return reference, t0


def _measured(monitor, reference, t0):
    """Odom stamps, positions, speeds, the plan's window and the tracking error in it."""
    stamps = np.array(monitor.odom_stamps)
    xy = np.array([(o[1], o[2]) for o in monitor.odom])
    speed = np.array([o[4] for o in monitor.odom])
    run = (stamps >= t0) & (stamps <= t0 + reference.duration)
    error = np.hypot(*(xy[run] - reference.sample_many(stamps[run] - t0).position).T)
    # the reference moves between its pre-actuation and its settling
    moving = np.hypot(*reference.sample_many(stamps[run] - t0).omega[:, :2].T) * 0.1 > 1e-3
    return stamps, xy, speed, run, error, stamps[run][np.flatnonzero(moving)]


@pytest.mark.parametrize('name', list(PATHS))
def test_a_curved_path_is_rolled_without_stopping_within_the_targets(rig, name):
    stack, monitor = rig
    x0, y0 = monitor.position()
    h = _across_the_axle(monitor.odom[-1][3])
    turn = np.array([[h[0], -h[1]], [h[1], h[0]]])
    pts = PATHS[name]() @ turn.T + [x0, y0]
    goal = pts[-1]
    timeouts = monitor.lockstep_timeouts(stack, WALL_CAP_S)
    n_plans, n_shell = len(monitor.plans), len(monitor.shell_plans)
    since = monitor.odom[-1][0]
    monitor.send_path(np.vstack([[x0, y0], pts]).tolist())
    reference, t0 = _follow(monitor, stack, n_plans, n_shell, goal, since, name)
    assert len(monitor.plans) == n_plans + 1, 'one continuous plan per goal'
    assert monitor.lockstep_timeouts(stack, WALL_CAP_S) == timeouts, \
        'every plant step waited for its command (the lockstep loop)'
    stamps, xy, speed, run, error, moving = _measured(monitor, reference, t0)
    final = math.hypot(xy[-1, 0] - goal[0], xy[-1, 1] - goal[1])
    first, last = moving[0], moving[-1]
    inner = (stamps > first + 1.0) & (stamps < last - 1.0)
    polyline_s = _polyline_duration(np.vstack([[x0, y0], pts]))
    to_goal = last - t0
    print(f'{name}: max tracking error {error.max() * 1e3:.2f} mm, final {final * 1e3:.2f} mm, '
          f'slowest {speed[inner].min():.3f} m/s, {to_goal:.2f} s to the goal vs polyline '
          f'{polyline_s:.2f} s ({100 * (1 - to_goal / polyline_s):.0f} % less)')
    assert error.max() <= TRACK_M, f'largest tracking error {error.max():.4f} m'
    assert final <= FINAL_M, f'final error {final:.4f} m'
    assert speed[inner].min() > MOVING_MPS, 'the robot slowed to a stop on the way'
    assert to_goal <= 0.7 * polyline_s, \
        f'{to_goal:.2f} s to the goal, the polyline mode {polyline_s:.2f} s'


def test_a_new_path_while_moving_is_spliced_on_without_a_stop(rig):
    """Replanning in continuous mode: the robot rolls on into the new path."""
    stack, monitor = rig
    x0, y0 = monitor.position()
    h = _across_the_axle(monitor.odom[-1][3])
    n = np.array([-h[1], h[0]])
    first = np.array([x0, y0]) + np.linspace(0.01, 2.0, 200)[:, None] * h
    n_plans = len(monitor.plans)
    since = monitor.odom[-1][0]
    monitor.send_path(np.vstack([[x0, y0], first]).tolist())
    assert monitor.spin_on_stack_clock(lambda: len(monitor.plans) > n_plans, 10.0, stack,
                                       WALL_CAP_S), 'no plan' + stack.log_tails()
    t_first = _stamp_ns(monitor.plans[-1]) * 1e-9
    # 2 s of the stack's clock on (start delay and pre-actuation, then rolling the line)
    assert monitor.spin_on_stack_clock(lambda: monitor.odom_stamps[-1] > t_first + 2.0, 10.0,
                                       stack, WALL_CAP_S)
    here = np.array(monitor.position())
    # on along the line for 1 m, then a left turn of radius 1 m: joinable while moving
    straight = here + np.linspace(0.01, 1.0, 100)[:, None] * h
    turn = np.linspace(0.0, 0.5 * math.pi, 80)[1:]
    arc = (straight[-1] + np.sin(turn)[:, None] * h
           + (1.0 - np.cos(turn))[:, None] * n)
    second = np.vstack([straight, arc])
    goal = second[-1]
    n_plans, n_shell = len(monitor.plans), len(monitor.shell_plans)
    timeouts = monitor.lockstep_timeouts(stack, WALL_CAP_S)
    monitor.send_path(np.vstack([here, second]).tolist())
    reference, t0 = _follow(monitor, stack, n_plans, n_shell, goal, since, 'the new path')
    log = (stack.log_dir / 'trajectory_generator.log').read_text(errors='replace')
    assert 'spliced on while moving, without a stop' in log, log[-2000:]
    assert monitor.lockstep_timeouts(stack, WALL_CAP_S) == timeouts
    stamps, xy, speed, run, error, moving = _measured(monitor, reference, t0)
    last = moving[-1]
    # moving from 1 s after the first plan's motion began to 1 s before the second's end
    between = (stamps > t_first + 2.0) & (stamps < last - 1.0)
    final = math.hypot(xy[-1, 0] - goal[0], xy[-1, 1] - goal[1])
    print(f'replan while moving: max tracking error {error.max() * 1e3:.2f} mm, final '
          f'{final * 1e3:.2f} mm, slowest {speed[between].min():.3f} m/s')
    assert speed[between].min() > MOVING_MPS, 'the robot stopped for the replan'
    assert error.max() <= TRACK_M and final <= FINAL_M
