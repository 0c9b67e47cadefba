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
Goal poses through the whole stack, in closed loop (issue 13).

One lockstep stack (plant_sim, fat_controller, trajectory_generator, path_input; no
recording) serves the tests in order, each from where the previous one left the robot: 10
random goal poses (position and any shell attitude), a pure turn in place and a goal pose
sent while the robot rolls, each to end SUCCEEDED within 5 mm and 2 deg, at rest for 0.5 s
of the stack's clock (``Monitor.at_goal`` with the attitude); and an unreachable attitude
tolerance, which ends ABORTED with its WARN at rest at the position.
path_input's closed loop (``pose_goal.*``) checks the attitude at rest after each plan and
corrects it, or ends the goal with a WARN. Lockstep: every plant step
waits for the command of the step before (up to 10 s of wall time: no controller dies here),
so the loop is the in-process sampled-data loop whatever the machine load; every wait is on
the stack's clock.
"""

import math
import os

import numpy as np
import pytest

from ros_sphere_robot.adapters.diagnostics import values_from_status, WARN
from ros_sphere_robot.core.kinematics import quat_multiply
from ros_sphere_robot.core.orientation import orientation_error
from ros_sphere_robot.tools.run_stack import Monitor, Stack

pytestmark = pytest.mark.integration
NS = f'it_pose_{os.getpid()}'
# Lockstep makes the loop exact at any factor: this only caps how fast the stack may run.
RTF = 2.0
GOAL_POS_M = 0.005    # a goal pose ends within 5 mm ...
GOAL_ATT_RAD = math.radians(2.0)   # ... and 2 deg (issue 13)
POS_TOL_M = 0.03      # where an unreachable tolerance leaves the robot, as test_stack's TOL_M
N_RANDOM = 10
REST_MPS = 0.01
GOAL_TIMEOUT_S = 90.0    # [s of the stack's clock]: a goal and its corrections
WALL_CAP_S = 900.0       # only a stack that stopped altogether gets there


@pytest.fixture(scope='module')
def rig(tmp_path_factory):
    base = tmp_path_factory.mktemp('pose')
    # The pose solver's wall-time budget (2 s) is a backstop for a starved machine, the
    # deterministic one is pose_goal.max_evaluations: loaded, a correction's solve can take
    # longer in wall time, and a rejected correction would end a goal this test is not about.
    patient = {'plant_sim': ['-p', 'lockstep_timeout_s:=10.0'],
               'path_input': ['-p', 'pose_solve_budget_s:=600.0']}
    stack = Stack(NS, base / 'logs', record=False, real_time_factor=RTF, lockstep=True,
                  executables=('plant_sim', 'fat_controller', 'trajectory_generator',
                               'path_input'), node_args=patient)
    monitor = None
    try:
        stack.start()
        monitor = Monitor(NS, name='it_pose_monitor')
        assert monitor.wait_ready(2, WALL_CAP_S, stack), f'stack not up: {stack.dead()}'
        yield stack, monitor
    finally:
        if monitor is not None:
            monitor.close()
        stack.stop()


def _tails(stack):
    return stack.log_tails(25)


def _pose_goal(monitor, stack, goal_xy, goal_q, send=None):
    """
    Send a goal pose; wait for path_input's verdict and the rest after it.

    Returns (succeeded, summary). Asserted on the way, whatever the verdict: it comes, and
    the robot ends at rest there: a SUCCEEDED goal within 5 mm and 2 deg of the goal pose
    (held 0.5 s), an ABORTED one with its WARN, within POS_TOL_M of the position.
    """
    since = monitor.odom[-1][0]
    n0 = len(monitor.diag_log)
    if send is None:
        assert monitor.deliver(lambda: monitor.send_pose(goal_xy, goal_q)), \
            'path_input did not answer the goal pose'
    else:
        send()
    assert _spin_on_clock(monitor, stack, lambda: monitor.pose_verdict(n0) is not None,
                          3 * GOAL_TIMEOUT_S), 'no verdict on the goal pose' + _tails(stack)
    verdict = monitor.pose_verdict(n0)
    succeeded = verdict.message.startswith('pose goal:')
    if succeeded:
        there = _spin_on_clock(monitor, stack, lambda: monitor.at_goal(
            goal_xy, GOAL_POS_M, REST_MPS, 0.5, since, goal_q, GOAL_ATT_RAD), 10.0)
    else:
        assert int.from_bytes(verdict.level, 'little') == WARN, verdict.message
        there = _spin_on_clock(monitor, stack, lambda: monitor.at_goal(
            goal_xy, POS_TOL_M, REST_MPS, 0.5, since), 10.0)
    s = monitor.summary(goal_xy, since, goal_q)
    assert there, (f'{verdict.message}: not at rest at the goal pose {goal_xy} {goal_q}: '
                   f'{s.lines()}' + _tails(stack))
    return succeeded, s


def _random_attitude(rng):
    """Return a uniformly random rotation (Shoemake) as a quaternion (x, y, z, w)."""
    u1, u2, u3 = rng.uniform(0.0, 1.0, 3)
    a, b = math.sqrt(1.0 - u1), math.sqrt(u1)
    return (a * math.sin(2 * math.pi * u2), a * math.cos(2 * math.pi * u2),
            b * math.sin(2 * math.pi * u3), b * math.cos(2 * math.pi * u3))


def test_random_goal_poses_each_end_within_5_mm_and_2_deg(rig):
    """
    10 random goal poses (0.2-0.6 m away, any shell attitude): each ends SUCCEEDED.

    SUCCEEDED means path_input measured the attitude at rest within its tolerance (0.03 rad),
    and ``_pose_goal`` asserts the robot then at rest within 5 mm and 2 deg for 0.5 s. Before
    the controller told the generator of a plan it re-timed (``retimed:`` on control_mode),
    a late plan's goal was checked before the plan had run, and the correction planned from
    there left 3 of 10 goals 3.7-11.3 deg off beside two test suites (issue 13's note).
    """
    stack, monitor = rig
    timeouts = monitor.lockstep_timeouts(stack, WALL_CAP_S)
    rng = np.random.default_rng(2026)
    verdicts = []
    for k in range(N_RANDOM):
        x0, y0 = monitor.position()
        r, heading = rng.uniform(0.2, 0.6), rng.uniform(-math.pi, math.pi)
        goal = (x0 + r * math.cos(heading), y0 + r * math.sin(heading))
        ok, s = _pose_goal(monitor, stack, goal, _random_attitude(rng))
        verdicts.append(f'pose {k}: {"SUCCEEDED" if ok else "ABORTED"}, '
                        f'{s.final_error_m * 1e3:.2f} mm, '
                        f'{math.degrees(s.final_orientation_error_rad):.2f} deg, '
                        f'{s.duration_s:.1f} s')
        print(verdicts[-1])
    succeeded = sum(v.split(': ')[1].startswith('SUCCEEDED') for v in verdicts)
    print(f'{succeeded} of {N_RANDOM} goal poses within 5 mm and 2 deg')
    assert succeeded == N_RANDOM, '\n'.join(verdicts) + _tails(stack)
    assert monitor.lockstep_timeouts(stack, WALL_CAP_S) == timeouts, \
        'every plant step waited for its command: the loop was the sampled-data loop'


def test_an_orientation_only_goal_turns_the_shell_90_deg_in_place(rig):
    """A quarter turn about the vertical at the same position: a rolled loop (holonomy)."""
    stack, monitor = rig
    x0, y0 = monitor.position()
    yaw = (0.0, 0.0, math.sin(math.pi / 4), math.cos(math.pi / 4))
    goal_q = tuple(quat_multiply(yaw, monitor.odom[-1][3]))
    assert orientation_error(monitor.odom[-1][3], goal_q) == pytest.approx(math.pi / 2)
    ok, s = _pose_goal(monitor, stack, (x0, y0), goal_q)
    print('turn in place:', 'SUCCEEDED' if ok else 'ABORTED', *s.lines(), sep='\n  ')
    assert ok, f'the turn in place was not reached: {s.lines()}' + _tails(stack)
    assert s.distance_m > 0.05, 'a turn about the vertical needs a rolled loop (holonomy)'


def _spin_on_clock(monitor, stack, cond, sim_s):
    """Spin until ``cond()``, a death, or ``sim_s`` of the stack's clock; return ``cond()``."""
    ok = monitor.spin_on_stack_clock(cond, sim_s, stack, WALL_CAP_S)
    assert not stack.dead(), f'a process died: {stack.dead()}' + _tails(stack)
    return ok


def test_a_goal_pose_given_while_moving_takes_over_and_ends_at_it(rig):
    """
    A goal pose sent while a path is rolling: the path is dropped, the pose reached.

    The generator plans on from the end of the current segment, not from the state the goal
    found the robot in, so path_input rolls to the position first and corrects the attitude
    from rest. Asserted as for every goal pose here (``_pose_goal``), and that nothing more
    is planned after the verdict (the dropped path does not come back).
    """
    stack, monitor = rig
    x0, y0 = monitor.position()
    n_plans = len(monitor.plans)
    monitor.send_path([(x0, y0), (x0 + 1.0, y0)])
    assert _spin_on_clock(monitor, stack, lambda: len(monitor.plans) > n_plans
                          and monitor.odom[-1][4] > 0.1, GOAL_TIMEOUT_S), \
        'the path did not get the robot rolling'
    x1, y1 = monitor.position()
    goal = (x1 - 0.2, y1 + 0.3)
    goal_q = tuple(quat_multiply((0.0, 0.0, math.sin(0.3), math.cos(0.3)),
                                 monitor.odom[-1][3]))
    speed = monitor.odom[-1][4]
    ok, s = _pose_goal(monitor, stack, goal, goal_q,
                       send=lambda: monitor.send_pose(goal, goal_q))
    print(f'goal pose sent at {speed:.2f} m/s:', 'SUCCEEDED' if ok else 'ABORTED', *s.lines(),
          sep='\n  ')
    assert ok, f'the goal pose given while moving was not reached: {s.lines()}' + _tails(stack)
    n_plans = len(monitor.plans)
    _spin_on_clock(monitor, stack, lambda: False, 3.0)
    assert len(monitor.plans) == n_plans, 'nothing is planned after the verdict (the path too)'
    assert monitor.at_goal(goal, POS_TOL_M, REST_MPS, 2.5, monitor.odom[0][0]), \
        'it stays at rest there'


def test_an_unreachable_tolerance_stops_cleanly_after_the_corrections(rig):
    stack, monitor = rig
    results = monitor.set_parameters('path_input', {
        'pose_goal.orientation_tolerance_rad': 1e-6, 'pose_goal.max_corrections': 2})
    assert all(r.successful for r in results), [r.reason for r in results]
    try:
        x0, y0 = monitor.position()
        goal = (x0 + 0.3, y0 - 0.2)
        goal_q = tuple(quat_multiply((0.0, 0.0, math.sin(0.4), math.cos(0.4)),
                                     monitor.odom[-1][3]))
        n0 = len(monitor.diag_log)
        assert monitor.deliver(lambda: monitor.send_pose(goal, goal_q))
        assert _spin_on_clock(monitor, stack, lambda: monitor.pose_verdict(n0) is not None,
                              3 * GOAL_TIMEOUT_S), \
            'no verdict on an unreachable tolerance' + _tails(stack)
        st = monitor.pose_verdict(n0)
        assert int.from_bytes(st.level, 'little') == WARN, st.message
        assert 'orientation tolerance not reached' in st.message, st.message
        since = monitor.odom[-1][0]
        # It stopped: at rest near the goal (the attempts each end there), and it stays.
        assert _spin_on_clock(monitor, stack, lambda: monitor.at_goal(
            goal, POS_TOL_M, REST_MPS, 1.0, since), 10.0), \
            'not at rest at the goal after the verdict' + _tails(stack)
        n_plans = len(monitor.plans)
        _spin_on_clock(monitor, stack, lambda: False, 3.0)
        assert len(monitor.plans) == n_plans, 'no correction after the verdict'
        # path_input runs on the stack's clock: a status stamped after the latest state
        status = monitor.status_after('path_input', WALL_CAP_S,
                                      after_ns=int(monitor.odom_stamps[-1] * 1e9), stack=stack)
        values = values_from_status(status)
        assert int(values['pose_corrections']) <= 2, values
        assert not stack.dead()
    finally:
        monitor.set_parameters('path_input', {'pose_goal.orientation_tolerance_rad': 0.03,
                                              'pose_goal.max_corrections': 3})
