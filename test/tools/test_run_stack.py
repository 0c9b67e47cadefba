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
run_stack ends a run at the plant's simulation failure instead of waiting out its timeout.

The Monitor's decision is checked on synthetic diagnostics; the main job is then run with an
initial state that blows up within the first simulated second (the pendulum spinning at
100 rad/s at a near-singular gimbal angle).
"""

import math
import os
import subprocess

from diagnostic_msgs.msg import DiagnosticArray, DiagnosticStatus
import pytest

from ros_sphere_robot.tools.run_stack import _attach_values, _parser, executable_path, Monitor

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


def test_negative_first_coordinates_are_values_as_written():
    args = _parser().parse_args(_attach_values(['--pose', '-0.3,0.2,0,0,0,1']))
    assert args.pose == (-0.3, 0.2, 0.0, 0.0, 0.0, 1.0)
    args = _parser().parse_args(_attach_values(['--path', '-1,0;-0.5,-.5', '--no-record']))
    assert args.path == [(-1.0, 0.0), (-0.5, -0.5)] and args.no_record
    args = _parser().parse_args(_attach_values(['--pose=-0.3,0,0,0,0,1', '--timeout', '5']))
    assert args.pose[0] == -0.3 and args.timeout == 5.0
    with pytest.raises(SystemExit):     # an option after --pose is still an option
        _parser().parse_args(_attach_values(['--pose', '--no-record']))


@pytest.mark.integration
def test_run_stack_ends_at_a_blow_up_with_exit_1_and_names_it(tmp_path):
    params = tmp_path / 'blow_up.yaml'
    params.write_text('/**/plant_sim:\n  ros__parameters:\n    initial:\n'
                      '      pendulum_hanging: false\n      q: [0.0, 1.5]\n'
                      '      q_dot: [0.0, 100.0]\n')
    proc = subprocess.run([str(executable_path('run_stack')), '--namespace', NS, '--no-record',
                           '--bag-dir', str(tmp_path), '--params-file', str(params),
                           '--timeout', '30'],
                          capture_output=True, text=True, timeout=500)
    out = proc.stdout
    print(out)
    assert proc.returncode == 1, out + proc.stderr
    failed = [ln for ln in out.splitlines() if "the plant's simulation failed" in ln]
    assert len(failed) == 1 and 'simulation failed at t =' in failed[0] and (
        'blow-up' in failed[0] or 'singularity' in failed[0]), (
        f'run_stack stops at the failure and names it, not at the timeout:\n{out}')
    assert 'did not come up' not in out and 'goal reached and at rest: yes' not in out


def test_the_stack_runs_fast_dds_over_udp_unless_the_environment_chooses():
    from ros_sphere_robot.tools.run_stack import stack_environment
    env = stack_environment({'PATH': '/bin'})
    assert env == {'PATH': '/bin', 'FASTDDS_BUILTIN_TRANSPORTS': 'UDPv4'}
    assert stack_environment({'FASTDDS_BUILTIN_TRANSPORTS': 'SHM'}) == {
        'FASTDDS_BUILTIN_TRANSPORTS': 'SHM'}, 'a choice of the environment is kept'
