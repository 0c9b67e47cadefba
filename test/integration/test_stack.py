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

The stack runs in lockstep on simulated time (issue 13), the plant being the clock at
``RSR_TEST_RTF`` (default 0.5) simulated seconds per wall second: each 5 ms step waits for the
controller's command computed from the state before, so the closed loop is the in-process
harness's sampled-data loop whatever the load (a busy machine slows the simulated clock
instead of starving the 200 Hz loop). Tests that assert tracking accuracy also assert that the
plant reported no lockstep timeout while they ran, and compare with the in-process prediction
of the same plan from the same state; waits for the robot are measured on the stack's clock.
With ``RSR_TEST_RTF=wall`` the stack runs on wall-clock time. Tests that need wall-clock time
(the controller's state watchdog, whose clock must keep running while the plant is stopped;
the wall-clock stack) assert only what holds under load.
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
GOAL_TIMEOUT_S = 30.0  # [s of the stack's clock]
#: A cap on any wait in wall time: only a stack that stopped altogether gets there.
WALL_CAP_S = 900.0
STEP_NS = 5_000_000   # one plant / control period [ns]
#: Live lockstep stack vs the in-process harness on the same plan from the same state
#: (test/tools/test_offline_run.py measures 5e-15 to 3e-8 m RMS, at most 9e-7 m at the end).
AGREE_M = 1e-5
SETTLE_S = 1.0        # compared after the plan's end [s]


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
        _record_full_state(monitor)
        assert monitor.wait_ready(3, 120.0, stack), \
            'stack did not come up: ' + str(stack.dead()) + _tails(stack)
        yield stack, monitor
    finally:
        if monitor is not None:
            monitor.close()
        stack.stop()


def _tails(stack):
    return stack.log_tails()


def _record_full_state(monitor):
    """Keep raw odom and joint_states by stamp, and the planned shell trajectories."""
    from nav_msgs.msg import Odometry
    from rclpy.qos import QoSProfile, ReliabilityPolicy
    from sensor_msgs.msg import JointState
    from trajectory_msgs.msg import MultiDOFJointTrajectory
    from ros_sphere_robot.adapters.wire import decode_odometry
    from ros_sphere_robot.adapters.qos import LATCHED_QOS
    monitor.raw_odom, monitor.raw_joints, monitor.shell_plans = {}, {}, []
    deep = QoSProfile(depth=1000, reliability=ReliabilityPolicy.RELIABLE)
    monitor.node.create_subscription(
        Odometry, 'odom', lambda d: monitor.raw_odom.__setitem__(decode_odometry(d)[0], d),
        deep, raw=True)
    monitor.node.create_subscription(
        JointState, 'joint_states',
        lambda d: monitor.raw_joints.__setitem__(_joint_stamp(d), d), deep, raw=True)
    monitor.node.create_subscription(MultiDOFJointTrajectory, 'planned_shell_trajectory',
                                     monitor.shell_plans.append, LATCHED_QOS)


def _joint_stamp(data):
    from rclpy.serialization import deserialize_message
    from sensor_msgs.msg import JointState
    stamp = deserialize_message(data, JointState).header.stamp
    return stamp.sec * 10**9 + stamp.nanosec


def _stamp_ns(msg):
    return msg.header.stamp.sec * 10**9 + msg.header.stamp.nanosec


def _spin_on_stack_clock(monitor, stack, cond, sim_s):
    return monitor.spin_on_stack_clock(cond, sim_s, stack, WALL_CAP_S)


def _roll_to(monitor, stack, goal_xy, send, timeout=GOAL_TIMEOUT_S):
    n_plans = len(monitor.plans)
    since = monitor.odom[-1][0]
    send()
    ok = _spin_on_stack_clock(monitor, stack, lambda: len(monitor.plans) > n_plans
                              and monitor.at_goal(goal_xy, TOL_M, REST_MPS, 0.5, since),
                              timeout)
    assert not stack.dead(), f'a process died: {stack.dead()}' + _tails(stack)
    return ok, since


def _predict(monitor, plan, shell_plan, span_s):
    """
    Run the in-process closed loop (core harness) of the live plan from the live start state.

    The same plan messages the controller rebuilt its reference from, the plant's state at
    the plan's stamp (odom + joint_states: the harness's t = 0), the installed configs.
    Returns {stamp_ns: (x, y)} of the true states, one per control period.
    """
    from nav_msgs.msg import Odometry
    from rclpy.serialization import deserialize_message
    from sensor_msgs.msg import JointState
    from ros_sphere_robot.adapters.state import state_from_messages
    from ros_sphere_robot.adapters.trajectory import messages_to_trajectory
    from ros_sphere_robot.core.harness import ClosedLoop
    from ros_sphere_robot.tools.offline_run import load_settings
    t0_ns = _stamp_ns(plan)
    assert monitor.spin_until(lambda: t0_ns in monitor.raw_odom
                              and t0_ns in monitor.raw_joints, 60.0), \
        'no state stamped with the plan (the plan is stamped with a plant tick)'
    x0 = state_from_messages(deserialize_message(monitor.raw_odom[t0_ns], Odometry),
                             deserialize_message(monitor.raw_joints[t0_ns], JointState))
    reference, _ = messages_to_trajectory(plan, shell_plan)
    cfg = load_settings()
    loop = ClosedLoop(reference, cfg.plant, controller_params=cfg.controller,
                      perturbations=cfg.perturbations, initial_state=x0.to_array())
    out = {}
    for _ in range(int(round(span_s * 1e9 / STEP_NS)) + 1):
        t, state, *_ = loop.step()
        out[t0_ns + int(round(t * 1e9))] = (float(state[0]), float(state[1]))
    return out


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
    timeouts = monitor.lockstep_timeouts(stack, WALL_CAP_S)
    n_plans, n_shell = len(monitor.plans), len(monitor.shell_plans)
    ok, since = _roll_to(monitor, stack, goal, lambda: monitor.send_path([(x0, y0), goal]))
    s = monitor.summary(goal, since)
    print('goal path:', *s.lines(), sep='\n  ')
    assert ok, f'robot not at the goal and at rest: {s.lines()}' + _tails(stack)
    assert s.final_error_m < TOL_M
    assert 0.55 < s.distance_m < 0.8, 'a 0.6 m straight path rolls about 0.6 m'
    assert len(monitor.plans) == n_plans + 1, 'a straight path is one plan'
    if timeouts is None:
        return                     # wall clock (RSR_TEST_RTF=wall): no exact loop to compare
    for node in ('plant_sim', 'fat_controller'):
        # on simulated time the loop's timing is the lockstep protocol's: no real-time priority
        assert 'real-time scheduling' not in \
            (stack.log_dir / f'{node}.log').read_text(errors='replace'), node
    assert monitor.lockstep_timeouts(stack, WALL_CAP_S) == timeouts, \
        'every plant step waited for its command: the loop ran as the sampled-data loop'
    # The same plan in-process, from the state at its stamp: the lockstep loop is that loop.
    assert monitor.spin_until(lambda: len(monitor.shell_plans) > n_shell, 30.0)
    plan, shell = monitor.plans[-1], monitor.shell_plans[-1]
    span_s = plan.points[-1].time_from_start.sec + plan.points[-1].time_from_start.nanosec \
        * 1e-9 + SETTLE_S
    predicted = _predict(monitor, plan, shell, span_s)
    end_ns = max(predicted)
    assert _spin_on_stack_clock(monitor, stack, lambda: end_ns in monitor.raw_odom,
                                span_s + 5.0), 'the stack clock did not reach the plan end'
    from ros_sphere_robot.adapters.wire import decode_odometry
    diff = [math.hypot(decode_odometry(monitor.raw_odom[t])[3][0] - x,
                       decode_odometry(monitor.raw_odom[t])[3][1] - y)
            for t, (x, y) in sorted(predicted.items()) if t in monitor.raw_odom]
    rms = math.sqrt(sum(d * d for d in diff) / len(diff))
    px, py = predicted[end_ns]
    predicted_error = math.hypot(px - goal[0], py - goal[1])
    print(f'live vs in-process over {len(diff)} of {len(predicted)} periods: RMS {rms:.3g} m, '
          f'final {diff[-1]:.3g} m; predicted final error {predicted_error * 1e3:.2f} mm')
    assert len(diff) == len(predicted), 'the monitor received every state of the run'
    assert predicted_error < TOL_M, 'in-process, the plan ends at the goal'
    assert rms < AGREE_M and diff[-1] < AGREE_M, (
        f'the lockstep stack runs the in-process loop of its plan: RMS {rms:.3g} m, final '
        f'{diff[-1]:.3g} m (> {AGREE_M} m)')


def test_goal_pose_brings_position_and_orientation(rig):
    stack, monitor = rig
    x0, y0 = monitor.position()
    goal = (x0 + 0.3, y0 + 0.1)
    # The shell turned by 45 deg about the vertical: only rolling a loop can do that
    # (holonomy; the shell cannot spin on the spot).
    yaw = (0.0, 0.0, math.sin(math.pi / 8), math.cos(math.pi / 8))
    goal_q = tuple(quat_multiply(yaw, monitor.odom[-1][3]))
    start_err = orientation_error(monitor.odom[-1][3], goal_q)
    timeouts = monitor.lockstep_timeouts(stack, WALL_CAP_S)
    n0 = len(monitor.diag_log)
    ok, since = _roll_to(monitor, stack, goal, lambda: monitor.send_pose(goal, goal_q),
                         timeout=45.0)
    # The goal ends with path_input's attitude check (and its corrections): wait for the
    # verdict and the rest after it, so the next test starts from a robot at rest.
    assert _spin_on_stack_clock(monitor, stack, lambda: monitor.pose_verdict(n0) is not None,
                                3 * GOAL_TIMEOUT_S), \
        'no verdict on the goal pose' + _tails(stack)
    after = monitor.odom[-1][0]
    ok = _spin_on_stack_clock(monitor, stack, lambda: monitor.at_goal(
        goal, TOL_M, REST_MPS, 0.5, after), GOAL_TIMEOUT_S)
    s = monitor.summary(goal, since, goal_q)
    print('goal pose:', *s.lines(), sep='\n  ')
    assert ok, f'robot not at the goal pose: {s.lines()}' + _tails(stack)
    assert start_err > 0.5, 'the test must ask for a real change of orientation'
    if timeouts is not None:
        assert monitor.lockstep_timeouts(stack, WALL_CAP_S) == timeouts, \
            'every plant step waited for its command: the loop ran as the sampled-data loop'
    assert s.final_orientation_error_rad < 0.15, \
        f'orientation error {s.final_orientation_error_rad:.3f} rad (from {start_err:.2f})'


def test_every_state_and_command_arrives_over_dds(rig):
    """
    Count one state and one command per lockstep step, over 5 s of the stack's clock.

    In lockstep each plant step publishes one state and the controller answers each with one
    command: odom stamps are consecutive 5 ms steps and effort_cmd arrives once per state.
    (Rates per wall second depend on the load and are measured by bench/bench_stack.py; the
    controller's own figure is per simulated second.)
    """
    stack, monitor = rig
    timeouts = monitor.lockstep_timeouts(stack, WALL_CAP_S)
    n0 = len(monitor.diag_log)
    k_odom, k_eff = len(monitor.odom), len(monitor.effort)
    t0 = monitor.odom_stamps[-1]
    assert monitor.spin_until(lambda: bool(stack.dead()) or monitor.odom_stamps[-1] >= t0 + 5.0,
                              WALL_CAP_S) and not stack.dead()
    # The commands of the states received so far: the last one may still be on its way.
    n_odom = len(monitor.odom) - k_odom
    monitor.spin_until(lambda: len(monitor.effort) - k_eff >= n_odom, 30.0)
    stamps = [round(t * 1e9) for t in monitor.odom_stamps[k_odom - 1:k_odom + n_odom]]
    steps = {b - a for a, b in zip(stamps, stamps[1:])}
    n_eff = len(monitor.effort) - k_eff
    print(f'{n_odom} states, {n_eff} commands over '
          f'{(stamps[-1] - stamps[0]) * 1e-9:.3f} s of the stack clock')
    if timeouts is None:
        assert steps and min(steps) > 0, 'odom stamps increase'
        return
    assert all(abs(d - STEP_NS) < 1000 for d in steps), \
        f'every plant step is published and delivered: steps {sorted(steps)[:5]} ns'
    assert abs(n_eff - n_odom) <= 1, \
        f'one command per state in lockstep: {n_eff} commands for {n_odom} states'
    assert monitor.lockstep_timeouts(stack, WALL_CAP_S) == timeouts, \
        'no step went without its command'
    ctrl = values_from_status(_status(monitor, 'fat_controller', n0))
    assert float(ctrl['control_rate_hz']) == pytest.approx(200.0, rel=0.05), \
        'the controller updates once per 5 ms of its (simulated) clock'


def _set_parameters(monitor, node, **values):
    return monitor.set_parameters(node, {k.replace('__', '.'): v for k, v in values.items()})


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
            and _level(st) == ERROR and words in st.message, 60.0), \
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
            and _level(st) == ERROR, 60.0), 'no ERROR diagnostic for an unreachable goal'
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
        and 'limits.max_swing_rad' in st.message, 60.0), 'the refusal must be diagnosed'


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
        assert monitor.spin_until(client.service_is_ready, 60.0)
        future = client.call_async(Trigger.Request())
        assert monitor.spin_until(future.done, 60.0) and future.result().success
    finally:
        monitor.node.destroy_client(client)


def test_plant_watchdog_stops_the_robot_when_the_controller_stops(rig):
    stack, monitor = rig
    # Controller paused: the plant's command watchdog takes over and says so: its drive safe
    # stop brings the robot to rest and holds it (ERROR 'controller lost'), or, with
    # drive_stop.enabled false, zero torque (WARN). The plant is reset first (at rest), so
    # that this test does not depend on how the previous ones ended. In lockstep the plant
    # stops waiting after one lockstep timeout, so the watchdog's simulated time runs on.
    stack.procs['fat_controller'].send_signal(signal.SIGSTOP)
    try:
        _reset_plant(monitor)
        n0 = len(monitor.diag_log)

        def stopped_and_reported():
            st = _status(monitor, 'plant_sim', n0)
            if st is None:
                return False
            if _level(st) == ERROR:
                return 'controller lost: drive safe stop: at rest' in st.message
            return (_level(st) == WARN and 'effort_cmd stale' in st.message
                    and [float(v) for v in values_from_status(st)['applied_torque_nm']
                         .split(',')] == [0.0, 0.0])
        assert monitor.spin_until(stopped_and_reported, WALL_CAP_S), \
            'a silent controller: the plant stops the robot and reports it: ' + \
            str(getattr(_status(monitor, 'plant_sim', n0), 'message', None))
        assert monitor.odom[-1][4] < REST_MPS, 'at rest'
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
                and _level(st) == ERROR, 60.0), 'no ERROR diagnostic for a stale state'
            assert monitor.spin_until(lambda: len(monitor.effort) > n_eff + 5, 60.0)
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
                  'diagnostics', 'received_goal_path', 'received_goal_pose'):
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
                           '--bag-dir', str(tmp_path), '--timeout', '300'] + rtf,
                          capture_output=True, text=True, timeout=WALL_CAP_S)
    print(proc.stdout)
    assert proc.returncode == 0, proc.stdout + proc.stderr
    out = proc.stdout
    for line in ('goal reached and at rest: yes', 'distance rolled:', 'final position error:',
                 'peak torque:', 'achieved rates:', 'stopped cleanly: yes'):
        assert line in out, f'summary line {line!r} missing:\n{out}'
    bag = [ln.split('bag: ', 1)[1] for ln in out.splitlines() if 'bag: ' in ln][0]
    assert os.path.isfile(os.path.join(bag, 'metadata.yaml')), 'the bag was written'


def test_wall_clock_stack_reaches_the_goal_or_stops_safely(tmp_path):
    """
    The real executables on wall-clock time, as on the robot (issue 11): goal or safe stop.

    On wall clock the loop depends on the machine keeping up with 200 Hz. What holds under
    any load: the plant never blows up, and the robot ends at rest, either within 5 mm of the
    goal or after a safe stop the controller reported (late periods, a state discontinuity:
    docs/operation.md); with no safe stop it must reach the goal. Whether a loaded machine
    gets there without a stop is measured by bench/bench_stress.py, not here.
    """
    ns = f'{NS}_wall'
    stack = Stack(ns, tmp_path / 'logs', record=False)
    monitor = None
    ctrl_log = stack.log_dir / 'fat_controller.log'

    def safe_stops():
        return ctrl_log.read_text(errors='replace').count('safe stop:') \
            if ctrl_log.is_file() else 0
    try:
        stack.start()
        monitor = Monitor(ns, name='wall_monitor')
        assert monitor.wait_ready(2, WALL_CAP_S, stack), 'stack did not come up' + _tails(stack)
        for node in ('plant_sim', 'fat_controller'):
            # the loop nodes run under SCHED_FIFO when allowed, or said why not (as root
            # in CI they are allowed); the diagnostics give the priority in force
            log = (stack.log_dir / f'{node}.log').read_text(errors='replace')
            applied = 'real-time scheduling: SCHED_FIFO priority 50 on' in log
            assert applied or 'real-time scheduling refused, running time-shared' in log, \
                f'{node} said nothing of its scheduling:\n{log[-2000:]}'
            status = monitor.status_after(node, 30.0, stack=stack)
            assert status is not None, f'no {node} diagnostics' + _tails(stack)
            values = values_from_status(status)
            assert values['realtime_priority'] == ('50' if applied else '0'), values
        since = time.monotonic()
        goal = (0.6, 0.0)
        assert monitor.deliver(lambda: monitor.send_path([(0.0, 0.0), goal]), wait_s=30.0), \
            'path_input did not answer the goal'
        stopped_at = []

        def reached():
            return bool(monitor.plans) and monitor.at_goal(goal, 0.005, REST_MPS, 0.5, since)

        def stopped_and_at_rest():
            if not stopped_at and safe_stops():
                stopped_at.append(time.monotonic())
            return bool(stopped_at) and monitor.at_goal(goal, math.inf, REST_MPS, 2.0,
                                                        stopped_at[0])
        ended = monitor.spin_until(lambda: bool(stack.dead()) or reached()
                                   or stopped_and_at_rest(), WALL_CAP_S)
        blown = [s.message for s in monitor.diag_log if 'simulation stopped' in s.message]
        assert not blown, f'the plant blew up: {blown}'
        s = monitor.summary(goal, since)
        print(f'wall clock: final error {s.final_error_m * 1e3:.1f} mm, {safe_stops()} safe '
              'stop(s)')
        assert ended and not stack.dead(), (
            f'not at rest on wall clock: final error {s.final_error_m * 1e3:.1f} mm, '
            f'{s.diagnostics}' + _tails(stack))
        if not safe_stops():
            assert reached(), (f'no safe stop, yet not at rest within 5 mm of {goal}: final '
                               f'error {s.final_error_m * 1e3:.1f} mm' + _tails(stack))
        assert stack.stop(), stack.return_codes
    finally:
        if monitor is not None:
            monitor.close()
        stack.stop()
