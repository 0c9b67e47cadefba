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
run_stack.monitor: the Monitor's decisions on synthetic odometry and diagnostics.

It ends a run at the plant's simulation failure (and at nothing else), skips a status stamped
before the call, and holds a goal pose reached only with its orientation; RunSummary prints
what a run measured.
"""

import math
import os

from diagnostic_msgs.msg import DiagnosticArray, DiagnosticStatus
import pytest

from ros_sphere_robot.tools.run_stack.monitor import Monitor, RunSummary

NS = f'rs_fail_{os.getpid()}'
BLOW_UP = ('simulation stopped: simulation failed at t = 1.2 s: |omega| exceeded 1000 rad/s '
           '(blow-up)')


def _array(*statuses):
    return DiagnosticArray(status=[DiagnosticStatus(level=level, name=name, message=message)
                                   for level, name, message in statuses])


@pytest.mark.ros
def test_monitor_flags_the_plants_simulation_failure_and_nothing_else(ros_context):
    monitor = Monitor(NS, context=ros_context)
    try:
        plant = f'/{NS}/plant_sim: plant'
        monitor._on_diag(_array(
            (DiagnosticStatus.WARN, plant, 'effort_cmd stale (> 0.1 s): zero torque'),
            (DiagnosticStatus.ERROR, plant, 'rejected parameter initial.q: out of range'),
            (DiagnosticStatus.ERROR, f'/{NS}/fat_controller: controller',
             'safe stop: pendulum lean 2 rad > lean_limit_rad 1.4 rad'),
            (DiagnosticStatus.OK, plant, 'simulating')))
        assert monitor.plant_failure is None, (
            "warnings, refused parameters and the controller's safe stop end no run: the "
            'plant still simulates')
        monitor._on_diag(_array((DiagnosticStatus.ERROR, plant, BLOW_UP)))
        assert monitor.plant_failure == f'{plant}: {BLOW_UP}', 'the failure, named in full'
        monitor._on_diag(_array((DiagnosticStatus.ERROR, plant,
                                 'simulation stopped: a later message')))
        assert monitor.plant_failure == f'{plant}: {BLOW_UP}', 'the first failure is kept'
    finally:
        monitor.close()


@pytest.mark.ros
def test_status_after_skips_a_status_stamped_before_the_call(ros_context):
    from builtin_interfaces.msg import Time
    monitor = Monitor(NS, context=ros_context)
    try:
        plant = f'/{NS}/plant_sim: plant'
        call_ns = 5_000_000_000
        old = _array((DiagnosticStatus.OK, plant, 'in flight at the call'))
        old.header.stamp = Time(sec=4, nanosec=900_000_000)
        monitor._on_diag(old)
        assert monitor.status_after('plant_sim', 0.05, after_ns=call_ns) is None, (
            'a status published before the call does not count, though received after it')
        new = _array((DiagnosticStatus.OK, f'/{NS}/fat_controller: controller', 'other'),
                     (DiagnosticStatus.OK, plant, 'published after the call'))
        new.header.stamp = Time(sec=5, nanosec=1)
        monitor._on_diag(new)
        found = monitor.status_after('plant_sim', 0.05, after_ns=call_ns)
        assert found is not None and found.message == 'published after the call'
    finally:
        monitor.close()


@pytest.mark.ros
def test_at_goal_of_a_pose_needs_the_orientation_too(ros_context):
    from ros_sphere_robot.core.orientation import orientation_error
    monitor = Monitor(NS, context=ros_context)
    try:
        goal_q = (0.0, 0.0, math.sin(0.25), math.cos(0.25))       # 0.5 rad about z
        near_q = (0.0, 0.0, math.sin(0.24), math.cos(0.24))       # 0.02 rad from it
        level = (0.0, 0.0, 0.0, 1.0)
        assert orientation_error(near_q, goal_q) == pytest.approx(0.02, abs=1e-9)
        for k in range(200):                                       # 1 s at rest at (1, 0)
            monitor.odom.append((float(k), 1.0, 0.0, level, 0.0))
            monitor.odom_stamps.append(k * 0.005)
        assert monitor.at_goal((1.0, 0.0), 0.005, 0.01, 0.5, 0.0)
        assert not monitor.at_goal((1.0, 0.0), 0.005, 0.01, 0.5, 0.0, goal_q, 0.035), (
            'at the position, 0.5 rad off the goal orientation: not at the goal pose')
        for k in range(200, 400):
            monitor.odom.append((float(k), 1.0, 0.0, near_q, 0.0))
            monitor.odom_stamps.append(k * 0.005)
        assert monitor.at_goal((1.0, 0.0), 0.005, 0.01, 0.5, 0.0, goal_q, 0.035)
    finally:
        monitor.close()


def test_run_summary_prints_what_the_run_measured():
    s = RunSummary(reached=True, duration_s=12.34, distance_m=2.8123, final_error_m=0.0123,
                   peak_torque_nm=1.5, odom_rate_hz=200.0, effort_rate_hz=199.5, plans=1,
                   bag='/tmp/bag', stopped_cleanly=True)
    assert s.lines() == [
        'goal reached and at rest: yes (12.3 s after the goal was sent, 1 plan(s))',
        'distance rolled: 2.812 m', 'final position error: 12.3 mm', 'peak torque: 1.500 N m',
        'achieved rates: odom 200.0 Hz, effort_cmd 199.5 Hz', 'bag: /tmp/bag',
        'stopped cleanly: yes']
    s.final_orientation_error_rad, s.reached, s.bag = math.radians(1.5), False, ''
    lines = s.lines()
    assert lines[0].startswith('goal reached and at rest: NO')
    assert 'final orientation error: 1.50 deg' in lines, 'a goal pose adds its orientation'
    assert 'bag: (not recorded)' in lines
    assert RunSummary().lines()[-1] == 'stopped cleanly: NO', 'nothing measured: not clean'
