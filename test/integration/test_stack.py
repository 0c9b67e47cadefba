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
The whole stack as separate processes, checked over DDS (issue 6).

One stack (plant_sim, fat_controller, trajectory_generator, path_input, mcap_recorder, each its
own process from ``lib/ros_sphere_robot``) serves the tests of this module in order: a goal
path, a goal pose, the achieved rates, the bad inputs, the watchdogs, and finally a clean
SIGINT stop with a readable bag. Each test starts from wherever the previous one left the
robot. The namespace is unique per test process; conftest gives the process its own
ROS_DOMAIN_ID and keeps discovery on localhost; every process is stopped by PID at the end.

The stack runs on simulated time, the plant being the clock at ``RSR_TEST_RTF`` (default 0.5)
simulated seconds per wall second, so that a busy machine (CI shares its two cores) cannot
starve the 200 Hz loops; every node's ``use_sim_time`` path is exercised on the way. With
``RSR_TEST_RTF=wall`` the stack runs on wall-clock time. The controller's state watchdog,
which needs a clock that keeps running while the plant is stopped, is checked on a small
wall-clock stack of plant and controller.
"""

import math
import os
import signal
import subprocess
import time

import pytest

from ros_sphere_robot.adapters.diagnostics import ERROR, values_from_status, WARN
from ros_sphere_robot.core.kinematics import quat_multiply
from ros_sphere_robot.core.orientation import orientation_error
from ros_sphere_robot.tools.run_stack import executable_path, Monitor, Stack
import yaml

pytestmark = pytest.mark.integration
NS = f'it_stack_{os.getpid()}'
TOL_M = 0.03          # position tolerance at the goal [m] (shell radius 0.1 m)
REST_MPS = 0.01       # at rest below this centre speed [m/s]
_RTF = os.environ.get('RSR_TEST_RTF', '0.5')
RTF = None if _RTF == 'wall' else float(_RTF)
SCALE = 1.0 / (RTF or 1.0)   # wall seconds per second of the stack's clock
GOAL_TIMEOUT_S = 30.0 * SCALE


@pytest.fixture(scope='module')
def rig(tmp_path_factory):
    base = tmp_path_factory.mktemp('stack')
    # Lockstep on simulated time: the loop is the in-process one whatever the load (issue 13).
    stack = Stack(NS, base / 'logs', record=True, bag_path=base / 'bag', real_time_factor=RTF,
                  lockstep=True)
    monitor = None
    try:
        stack.start()
        monitor = Monitor(NS, name='it_monitor')
        assert monitor.wait_ready(3, 120.0, stack), \
            'stack did not come up: ' + str(stack.dead()) + _tails(stack)
        yield stack, monitor
    finally:
        if monitor is not None:
            monitor.close()
        stack.stop()


def _tails(stack):
    return ''.join(f'\n--- {exe} ---\n{stack.log_tail(exe)}' for exe in stack.executables)


def _roll_to(monitor, stack, goal_xy, send, timeout=GOAL_TIMEOUT_S):
    n_plans = len(monitor.plans)
    since = monitor.odom[-1][0]
    send()
    ok = monitor.spin_until(
        lambda: bool(stack.dead()) or (len(monitor.plans) > n_plans and monitor.at_goal(
            goal_xy, TOL_M, REST_MPS, 0.5, since)), timeout)
    assert not stack.dead(), f'a process died: {stack.dead()}' + _tails(stack)
    return ok, since


def _status(monitor, node, since_index=0):
    name = f'/{NS}/{node}'
    found = [s for s in monitor.diag_log[since_index:] if s.name.startswith(name)]
    return found[-1] if found else None


def _level(status):
    return int.from_bytes(status.level, 'little')


def test_goal_path_rolls_the_robot_to_the_goal_and_stops(rig):
    stack, monitor = rig
    x0, y0 = monitor.position()
    goal = (x0 + 0.6, y0)
    ok, since = _roll_to(monitor, stack, goal, lambda: monitor.send_path([(x0, y0), goal]))
    s = monitor.summary(goal, since)
    print('goal path:', *s.lines(), sep='\n  ')
    assert ok, f'robot not at the goal and at rest: {s.lines()}' + _tails(stack)
    assert s.final_error_m < TOL_M
    assert 0.55 < s.distance_m < 0.8, 'a 0.6 m straight path rolls about 0.6 m'


def test_goal_pose_brings_position_and_orientation(rig):
    stack, monitor = rig
    x0, y0 = monitor.position()
    goal = (x0 + 0.3, y0 + 0.1)
    # The shell turned by 45 deg about the vertical: only rolling a loop can do that
    # (holonomy; the shell cannot spin on the spot).
    yaw = (0.0, 0.0, math.sin(math.pi / 8), math.cos(math.pi / 8))
    goal_q = tuple(quat_multiply(yaw, monitor.odom[-1][3]))
    start_err = orientation_error(monitor.odom[-1][3], goal_q)
    ok, since = _roll_to(monitor, stack, goal, lambda: monitor.send_pose(goal, goal_q),
                         timeout=45.0 * SCALE)
    s = monitor.summary(goal, since, goal_q)
    print('goal pose:', *s.lines(), sep='\n  ')
    assert ok, f'robot not at the goal pose: {s.lines()}' + _tails(stack)
    assert start_err > 0.5, 'the test must ask for a real change of orientation'
    assert s.final_orientation_error_rad < 0.15, \
        f'orientation error {s.final_orientation_error_rad:.3f} rad (from {start_err:.2f})'


def test_rates_reported_by_the_nodes_match_what_arrives_over_dds(rig):
    stack, monitor = rig
    n0 = len(monitor.diag_log)
    k_odom, k_eff = len(monitor.odom), len(monitor.effort)
    monitor.spin_for(5.0)
    odom = monitor.odom_stamps[k_odom:]
    effort = monitor.effort[k_eff:]
    # Rates over the plant's own time (odom stamps; the monitor's deep queue loses nothing
    # when it is briefly starved), against what the nodes report about their own loops.
    odom_hz = (len(odom) - 1) / (odom[-1] - odom[0])
    effort_hz = (len(effort) - 1) / (effort[-1][0] - effort[0][0]) * SCALE
    plant = values_from_status(_status(monitor, 'plant_sim', n0))
    ctrl = values_from_status(_status(monitor, 'fat_controller', n0))
    # In clock mode the plant counts its ticks per wall second; per simulated second they are
    # SCALE times more. The controller counts on its own (simulated) clock.
    ticks_hz = float(plant['tick_rate_hz']) * SCALE
    print(f'odom {odom_hz:.1f} Hz received (plant ticks {ticks_hz:.1f} Hz), effort_cmd '
          f'{effort_hz:.1f} Hz received (controller {ctrl["control_rate_hz"]} Hz), per second '
          'of the stack clock')
    assert odom_hz == pytest.approx(ticks_hz, rel=0.2), \
        'every plant tick publishes odom and DDS delivers it'
    assert effort_hz == pytest.approx(float(ctrl['control_rate_hz']), rel=0.25), \
        'every control update publishes effort_cmd and DDS delivers it'


def _set_parameters(monitor, node, **values):
    from rcl_interfaces.srv import SetParameters
    from rclpy.parameter import Parameter
    client = monitor.node.create_client(SetParameters, f'/{NS}/{node}/set_parameters')
    try:
        assert monitor.spin_until(client.service_is_ready, 10.0)
        future = client.call_async(SetParameters.Request(parameters=[
            Parameter(k.replace('__', '.'), value=v).to_parameter_msg()
            for k, v in values.items()]))
        assert monitor.spin_until(future.done, 10.0)
        return future.result().results
    finally:
        monitor.node.destroy_client(client)


def test_bad_inputs_are_refused_and_the_robot_stays(rig):
    stack, monitor = rig
    x0, y0 = monitor.position()
    n_contact, n_plans = len(monitor.contact_paths), len(monitor.plans)
    cases = [
        ([], 'goal_path', 'empty'),
        ([(x0 + 0.5, y0)], 'goal_path', 'single pose'),
        ([(x0, y0), (math.nan, y0)], 'goal_path', 'not finite'),
        ([(x0, y0), (x0, math.inf)], 'goal_path', 'not finite'),
        ([(x0, y0), (5e4, y0)], 'goal_path', 'max_coordinate_m'),
        ([(x0 + 0.1 * i / 5001, y0) for i in range(5001)], 'goal_path', 'max_poses'),
        ([(x0, y0), (x0 + 0.5, y0)], 'goal_path', "frame_id 'map'"),
        ([(x0, y0)] * 4, 'goal_path', 'coincide'),
    ]
    for points, _, words in cases:
        n0 = len(monitor.diag_log)
        frame = 'map' if 'map' in words else 'odom'
        monitor.send_path(points, frame_id=frame)
        # The periodic status repeats the previous refusal: wait for this one.
        assert monitor.spin_until(
            lambda: (st := _status(monitor, 'path_input', n0)) is not None
            and _level(st) == ERROR and words in st.message, 10.0), \
            f'no ERROR diagnostic naming {words!r}: {_status(monitor, "path_input", n0)}'

    # An unreachable goal: with one swing of at most 0.5 s (about 0.1 m), 0.6 m cannot be
    # planned; the trajectory generator refuses it.
    results = _set_parameters(monitor, 'trajectory_generator', limits__max_duration_s=0.5,
                              limits__max_swings=1)
    assert all(r.successful for r in results), [r.reason for r in results]
    n0 = len(monitor.diag_log)
    monitor.send_path([(x0, y0), (x0 + 0.6, y0)])
    try:
        assert monitor.spin_until(
            lambda: (st := _status(monitor, 'trajectory_generator', n0)) is not None
            and _level(st) == ERROR, 20.0), 'no ERROR diagnostic for an unreachable goal'
        assert 'cannot be planned' in _status(monitor, 'trajectory_generator', n0).message
    finally:
        _set_parameters(monitor, 'trajectory_generator', limits__max_duration_s=0.0,
                        limits__max_swings=32)
    assert len(monitor.contact_paths) == n_contact + 1, \
        'only the well-formed (unreachable) path became a contact path'
    assert len(monitor.plans) == n_plans, 'no bad input may replace the last good plan'
    monitor.spin_for(1.0)
    x1, y1 = monitor.position()
    assert math.hypot(x1 - x0, y1 - y0) < TOL_M, 'the robot stays where its last plan ended'
    assert not stack.dead()


def test_out_of_range_parameter_at_runtime_is_refused_with_a_diagnostic(rig):
    stack, monitor = rig
    n0 = len(monitor.diag_log)
    result = _set_parameters(monitor, 'trajectory_generator', limits__max_swing_rad=25.0)[0]
    assert not result.successful, 'a swing beyond pi must be refused'
    assert monitor.spin_until(
        lambda: (st := _status(monitor, 'trajectory_generator', n0)) is not None
        and 'limits.max_swing_rad' in st.message, 10.0), 'the refusal must be diagnosed'


def test_out_of_range_parameter_at_start_runs_on_defaults(tmp_path):
    ns = f'{NS}_bad_param'
    cmd = [str(executable_path('path_input')), '--ros-args', '-r', f'__ns:=/{ns}',
           '-p', 'limits.max_poses:=-5']
    proc = subprocess.Popen(cmd, stdout=subprocess.PIPE, stderr=subprocess.STDOUT)
    monitor = Monitor(ns, name='bad_param_monitor')
    try:
        assert monitor.spin_until(lambda: _status_any(monitor, 'path_input') is not None, 30.0)
        status = _status_any(monitor, 'path_input')
        assert _level(status) == ERROR and 'limits.max_poses' in status.message
        assert proc.poll() is None, 'the node keeps running on the default'
    finally:
        monitor.close()
        proc.send_signal(signal.SIGINT)
        out = proc.communicate(timeout=20)[0].decode(errors='replace')
    assert proc.returncode == 0
    assert out.count('limits.max_poses') >= 1, 'one clear log line names the parameter'


def _status_any(monitor, node):
    found = [s for s in monitor.diag_log if s.name.endswith(f'/{node}: path input')]
    return found[-1] if found else None


def _reset_plant(monitor):
    from std_srvs.srv import Trigger
    client = monitor.node.create_client(Trigger, f'/{NS}/reset')
    try:
        assert monitor.spin_until(client.service_is_ready, 10.0)
        future = client.call_async(Trigger.Request())
        assert monitor.spin_until(future.done, 10.0) and future.result().success
    finally:
        monitor.node.destroy_client(client)


def test_watchdogs_zero_torque_when_a_stream_stops(rig):
    stack, monitor = rig
    # Controller paused: the plant's command watchdog applies zero torque and says so. (The
    # plant is reset first, so that this test does not depend on how the previous ones ended.)
    stack.procs['fat_controller'].send_signal(signal.SIGSTOP)
    try:
        _reset_plant(monitor)
        n0 = len(monitor.diag_log)

        def zero_and_reported():
            # In lockstep the plant steps once per lockstep timeout without a command: the
            # report and the zero torque of the next step come in either order.
            st = _status(monitor, 'plant_sim', n0)
            return (st is not None and _level(st) == WARN and 'effort_cmd' in st.message
                    and [float(v) for v in values_from_status(st)['applied_torque_nm']
                         .split(',')] == [0.0, 0.0])
        assert monitor.spin_until(zero_and_reported, 20.0), \
            'a silent controller: the plant applies zero torque and reports it'
    finally:
        stack.procs['fat_controller'].send_signal(signal.SIGCONT)
    monitor.spin_for(1.0)
    assert not stack.dead()


def test_controller_state_watchdog_zero_torque_when_the_plant_stops(tmp_path):
    ns = f'{NS}_watchdog'
    stack = Stack(ns, tmp_path / 'logs', record=False,
                  executables=('plant_sim', 'fat_controller'))
    monitor = None
    try:
        stack.start()
        monitor = Monitor(ns, name='watchdog_monitor')
        assert monitor.spin_until(lambda: len(monitor.effort) > 20 or bool(stack.dead()),
                                  120.0) and not stack.dead(), 'plant and controller up'
        n0, n_eff = len(monitor.diag_log), len(monitor.effort)
        stack.procs['plant_sim'].send_signal(signal.SIGSTOP)
        try:
            assert monitor.spin_until(
                lambda: (st := _status_of(monitor, ns, 'fat_controller', n0)) is not None
                and _level(st) == ERROR, 10.0), 'no ERROR diagnostic for a stale state'
            assert monitor.spin_until(lambda: len(monitor.effort) > n_eff + 5, 5.0)
            assert monitor.effort[-1][1:] == (0.0, 0.0), 'stale state -> zero torque'
        finally:
            stack.procs['plant_sim'].send_signal(signal.SIGCONT)
        assert stack.stop(), stack.return_codes
    finally:
        if monitor is not None:
            monitor.close()
        stack.stop()


def _status_of(monitor, ns, node, since_index=0):
    found = [s for s in monitor.diag_log[since_index:] if s.name.startswith(f'/{ns}/{node}')]
    return found[-1] if found else None


def test_stack_stops_cleanly_and_the_bag_holds_the_run(rig):
    stack, monitor = rig
    assert stack.stop(), f'every process must exit 0 on SIGINT: {stack.return_codes}'
    meta = yaml.safe_load((stack.bag_path / 'metadata.yaml').read_text())
    counts = {t['topic_metadata']['name']: t['message_count']
              for t in meta['rosbag2_bagfile_information']['topics_with_message_count']}
    for topic in ('odom', 'effort_cmd', 'goal_path', 'contact_path', 'planned_trajectory',
                  'diagnostics'):
        assert counts.get(f'/{NS}/{topic}', 0) > 0, f'{topic} not recorded: {counts}'

    # The live bag, read back by two independent readers: every message decodes with the
    # reader's own definitions (rosbags) and with the schemas stored in the file (mcap_ros2),
    # both see the counts of metadata.yaml, and the odom stamps are intact (increasing, one
    # 5 ms period apart: the plant publishes every state at 200 Hz of its clock).
    from mcap.reader import make_reader
    from mcap_ros2.decoder import DecoderFactory
    from rosbags.rosbag2 import Reader
    from rosbags.typesys import get_typestore, Stores

    store = get_typestore(Stores.ROS2_JAZZY)
    seen: dict = {}
    with Reader(stack.bag_path) as reader:
        for conn, _, data in reader.messages():
            store.deserialize_cdr(bytes(data), conn.msgtype)
            seen[conn.topic] = seen.get(conn.topic, 0) + 1
    assert seen == {t: n for t, n in counts.items() if n}, 'rosbags sees every message'
    (mcap_file,) = stack.bag_path.glob('*.mcap')
    stamps, decoded = [], {}
    with open(mcap_file, 'rb') as f:
        for _, channel, _, msg in make_reader(
                f, decoder_factories=[DecoderFactory()]).iter_decoded_messages():
            decoded[channel.topic] = decoded.get(channel.topic, 0) + 1
            if channel.topic == f'/{NS}/odom':
                stamps.append(msg.header.stamp.sec * 10**9 + msg.header.stamp.nanosec)
    assert decoded == seen, 'mcap + mcap_ros2 decode the same messages'
    steps = {b - a for a, b in zip(stamps, stamps[1:])}
    assert steps and min(steps) > 0, 'odom stamps strictly increasing'
    assert steps <= {5_000_000 * k for k in range(1, 11)}, \
        f'odom stamps are whole 5 ms periods of the plant clock, got steps {sorted(steps)[:5]}'


def test_main_job_runs_the_stack_to_the_goal_and_exits_0(tmp_path):
    exe = str(executable_path('run_stack'))
    rtf = ['--wall-clock'] if RTF is None else ['--real-time-factor', str(RTF)]
    proc = subprocess.run([exe, '--namespace', f'{NS}_main', '--path', '0,0;0.4,0',
                           '--bag-dir', str(tmp_path), '--timeout', '30'] + rtf,
                          capture_output=True, text=True, timeout=300)
    print(proc.stdout)
    assert proc.returncode == 0, proc.stdout + proc.stderr
    out = proc.stdout
    for line in ('goal reached and at rest: yes', 'distance rolled:', 'final position error:',
                 'peak torque:', 'achieved rates:', 'stopped cleanly: yes'):
        assert line in out, f'summary line {line!r} missing:\n{out}'
    bag = [ln.split('bag: ', 1)[1] for ln in out.splitlines() if 'bag: ' in ln][0]
    assert os.path.isfile(os.path.join(bag, 'metadata.yaml')), 'the bag was written'


def test_wall_clock_stack_reaches_the_goal(tmp_path):
    """
    The real executables on wall-clock time, as on the robot, reach the goal (issue 11).

    Asserts the goal, never a speed: on a loaded machine the controller's supervisor may stop
    the robot safely and resume (the generator then plans the rest from where it stopped), so
    what must hold is that the robot ends at rest at the goal and the plant never blew up.
    """
    ns = f'{NS}_wall'
    stack = Stack(ns, tmp_path / 'logs', record=False)
    monitor = None
    try:
        stack.start()
        monitor = Monitor(ns, name='wall_monitor')
        assert monitor.wait_ready(2, 120.0, stack), 'stack did not come up' + _tails(stack)
        since = time.monotonic()
        goal = (0.6, 0.0)
        assert monitor.deliver(lambda: monitor.send_path([(0.0, 0.0), goal])), \
            'path_input did not answer the goal'
        reached = monitor.spin_until(
            lambda: bool(stack.dead()) or (bool(monitor.plans) and monitor.at_goal(
                goal, 0.005, REST_MPS, 0.5, since)), 240.0)
        blown = [s.message for s in monitor.diag_log if 'simulation stopped' in s.message]
        assert not blown, f'the plant blew up: {blown}'
        s = monitor.summary(goal, since)
        assert reached and not stack.dead(), (
            f'not at rest within 5 mm of {goal} on wall clock: final error '
            f'{s.final_error_m * 1e3:.1f} mm, {s.diagnostics}' + _tails(stack))
        assert stack.stop(), stack.return_codes
    finally:
        if monitor is not None:
            monitor.close()
        stack.stop()
