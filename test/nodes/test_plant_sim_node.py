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
plant_sim node: rates, command hold and watchdog, bad input, parameters, /clock mode.

The node runs in-process in an isolated rclpy context next to a probe node; the monitors it
relies on (``StalenessWatchdog``, ``RateMonitor``) are tested without ROS in
test/core/test_monitoring.py.
"""

import math
import os
from pathlib import Path
import signal
import subprocess
import time

from ament_index_python.packages import get_package_prefix, get_package_share_directory
from diagnostic_msgs.msg import DiagnosticArray, DiagnosticStatus
from nav_msgs.msg import Odometry
import numpy as np
import pytest
from rclpy.executors import SingleThreadedExecutor
from rclpy.node import Node
from rclpy.parameter import Parameter

from ros_sphere_robot.adapters.diagnostics import values_from_status
from ros_sphere_robot.adapters.paths import stamp_to_ns
from ros_sphere_robot.adapters.qos import COMMAND_QOS, DIAGNOSTICS_QOS, STATE_QOS
from ros_sphere_robot.adapters.state import effort_to_msg
from ros_sphere_robot.core.actuator import ActuatorParams
from ros_sphere_robot.core.braking import BrakeLimits
from ros_sphere_robot.core.controller import ControllerParams
from ros_sphere_robot.core.drive_stop import DriveStopParams
from ros_sphere_robot.core.model import SphereParams
from ros_sphere_robot.core.parameters import iter_specs
from ros_sphere_robot.core.perturbations import Perturbations
from ros_sphere_robot.nodes.plant_sim_node import PlantSimNode
from ros_sphere_robot.params.fat_controller import FatControllerParams
from ros_sphere_robot.params.plant_sim import InitialState, PlantSimParams

from rosgraph_msgs.msg import Clock
from sensor_msgs.msg import JointState
from std_msgs.msg import Float64MultiArray
from visualization_msgs.msg import MarkerArray

pytestmark = pytest.mark.ros
MS = 1_000_000
PKG = 'ros_sphere_robot'


def median_window_rate(times, window=1.0):
    """
    Return the median message rate [Hz] over consecutive ``window``-second windows.

    The 2 cores of the test machine are shared: the median over 1-s windows ignores a window
    in which another process starved the node, yet still fails a wrongly configured rate.
    """
    t = np.asarray(times, dtype=float)
    edges = np.arange(t[0], t[-1] - window + 1e-9, window)
    assert len(edges) >= 3, f'too short a measurement: {t[-1] - t[0]:.2f} s'
    counts = [np.count_nonzero((t >= e) & (t < e + window)) for e in edges]
    return float(np.median(counts)) / window


# -- the node -------------------------------------------------------------------------------
class Probe:
    """The plant node plus a probe node that records what the plant publishes."""

    def __init__(self, ctx, overrides=(), ns='/plant_test', cli_args=None):
        self.ns = ns
        self.plant = PlantSimNode(context=ctx, namespace=ns, cli_args=cli_args,
                                  parameter_overrides=list(overrides))
        self.node = Node('probe', context=ctx, namespace=ns)
        self.odom, self.joints, self.diag, self.markers, self.clock = [], [], [], [], []
        self.node.create_subscription(
            Odometry, 'odom', lambda m: self.odom.append((time.monotonic(), m)), STATE_QOS)
        self.node.create_subscription(JointState, 'joint_states', self.joints.append,
                                      STATE_QOS)
        self.node.create_subscription(DiagnosticArray, 'diagnostics', self.diag.append,
                                      DIAGNOSTICS_QOS)
        self.node.create_subscription(MarkerArray, 'markers', self.markers.append, 10)
        self.node.create_subscription(Clock, '/clock', self.clock.append, 10)
        self.cmd = self.node.create_publisher(Float64MultiArray, 'effort_cmd', COMMAND_QOS)
        self.executor = SingleThreadedExecutor(context=ctx)
        self.executor.add_node(self.plant)
        self.executor.add_node(self.node)

    def spin(self, seconds, command=None, every=2):
        """Spin for ``seconds``; publish ``command`` (a message) every ``every`` odom."""
        end = time.monotonic() + seconds
        n = len(self.odom)
        while time.monotonic() < end:
            self.executor.spin_once(timeout_sec=0.005)
            if command is not None and len(self.odom) >= n + every:
                n = len(self.odom)
                self.cmd.publish(command)

    def wait_for_odom(self, timeout=10.0):
        end = time.monotonic() + timeout
        while not self.odom and time.monotonic() < end:
            self.executor.spin_once(timeout_sec=0.01)
        assert self.odom, 'plant_sim published no odom'

    def status(self):
        """Collect the plant's status now (not at its next diagnostics tick)."""
        n = len(self.diag)
        self.plant._diagnostics.publish()
        end = time.monotonic() + 2.0
        while len(self.diag) == n and time.monotonic() < end:
            self.executor.spin_once(timeout_sec=0.01)
        return self.diag[-1].status[0]

    def close(self):
        self.executor.shutdown()
        self.node.destroy_node()
        self.plant.destroy_node()


@pytest.fixture
def probe(ros_context):
    made = []

    def make(*args, **kwargs):
        made.append(Probe(ros_context, *args, **kwargs))
        return made[-1]

    yield make
    for p in made:
        p.close()


@pytest.fixture
def plant_process():
    """Start the installed plant_sim executable in its own process (killed afterwards)."""
    procs = []

    def start(ns, *ros_args):
        exe = Path(get_package_prefix(PKG)) / 'lib' / PKG / 'plant_sim'
        procs.append(subprocess.Popen([str(exe), '--ros-args', '-r', f'__ns:={ns}', *ros_args],
                                      stdout=subprocess.DEVNULL, stderr=subprocess.PIPE))
        return procs[-1]

    yield start
    for proc in procs:
        proc.send_signal(signal.SIGINT)
        try:
            proc.wait(timeout=10)
        except subprocess.TimeoutExpired:
            proc.kill()
            proc.wait()


def test_rates_and_exact_integration_time(ros_context, plant_process):
    ns = f'/plant_rate_{os.getpid()}'
    proc = plant_process(ns, '-p', 'markers_rate_hz:=20.0', '-p', 'diagnostics_rate_hz:=2.0')
    node = Node('rate_probe', context=ros_context, namespace=ns)
    odom, joints, markers, diag = [], [], [], []
    odom_wall = []

    def on_odom(m):
        odom.append((time.monotonic(), m))
        odom_wall.append((time.time_ns(), m))
    node.create_subscription(Odometry, 'odom', on_odom, STATE_QOS)
    node.create_subscription(JointState, 'joint_states', joints.append, STATE_QOS)
    node.create_subscription(MarkerArray, 'markers', markers.append, 10)
    node.create_subscription(DiagnosticArray, 'diagnostics', diag.append, DIAGNOSTICS_QOS)
    executor = SingleThreadedExecutor(context=ros_context)
    executor.add_node(node)
    try:
        end = time.monotonic() + 120.0
        while len(odom) < 200 and time.monotonic() < end and proc.poll() is None:
            executor.spin_once(timeout_sec=0.05)
        assert len(odom) >= 200, f'plant_sim published no odom: {proc.stderr.read1()!r}'
        odom.clear()
        odom_wall.clear()
        joints.clear()
        markers.clear()
        end = time.monotonic() + 5.0
        while time.monotonic() < end:
            executor.spin_once(timeout_sec=0.05)
    finally:
        executor.shutdown()
        node.destroy_node()
    # What holds however loaded the machine is (the achieved rates are bench_stack's):
    recv = np.array([t for t, _ in odom])
    stamps = np.array([stamp_to_ns(m.header.stamp) for _, m in odom])
    assert len(recv) > 0
    rate = median_window_rate(stamps / 1e9)
    assert 0.0 < rate <= 200.0 * 1.05, f'odom at {rate:.1f} Hz: never above the configured 200'
    assert abs(len(joints) - len(recv)) <= 2, 'joint_states are published with every odom'
    assert 0 < len(markers) <= 20 * 5.0 * 1.1 + 1, 'markers at most at their 20 Hz'
    steps = np.diff(stamps)
    assert np.all(steps % MS == 0) and np.all(steps > 0), (
        'the state advances by whole 1 ms integration steps')
    received_ns = np.array([n for n, _ in odom_wall])
    assert np.all(stamps[-len(received_ns):] <= received_ns), (
        'each state is stamped with its simulated time, which follows the clock: never ahead')
    vals = values_from_status(diag[-1].status[0])
    assert float(vals['integration_rate_hz']) == 1000.0 and float(vals['tick_rate_hz']) > 0.0
    assert list(joints[-1].effort) == [0.0, 0.0], 'no command: zero torque'
    last = odom[-1][1]
    assert (last.header.frame_id, last.child_frame_id) == ('odom', 'base_link')
    assert abs(last.pose.pose.position.x) < 1e-12, 'at rest with zero torque: stays at rest'


def test_command_is_held_then_dropped_by_the_watchdog(probe):
    """With the drive stop disabled a stale command becomes zero torque (the old behaviour)."""
    p = probe([Parameter('command_timeout_s', value=0.2),
               Parameter('diagnostics_rate_hz', value=10.0),
               Parameter('drive_stop.enabled', value=False)])
    p.wait_for_odom()
    p.spin(1.0, command=effort_to_msg([0.05, -0.03]))
    applied = p.joints[-1]
    assert list(applied.effort) == [0.05, -0.03], 'the held command is the applied torque'
    q_dot = np.array(applied.velocity)
    assert q_dot[0] > 0.0 and q_dot[1] < 0.0, (
        'a positive tau1 / negative tau2 swings the pendulum the same ways')
    assert p.status().level == DiagnosticStatus.OK
    p.spin(0.6)  # no more commands: stale after 0.2 s
    assert list(p.joints[-1].effort) == [0.0, 0.0], 'a stale command must become zero torque'
    st = p.status()
    assert st.level == DiagnosticStatus.WARN and 'stale' in st.message
    assert int(values_from_status(st)['commands_received']) >= 50


def test_bad_commands_are_rejected_and_the_last_good_one_kept(probe):
    p = probe([Parameter('command_timeout_s', value=5.0),
               Parameter('diagnostics_rate_hz', value=10.0)])
    p.wait_for_odom()
    p.spin(0.3, command=effort_to_msg([0.02, 0.01]))
    for data in ([math.nan, 0.0], [1.0], [0.0, math.inf, 1.0]):
        p.spin(0.2, command=Float64MultiArray(data=data))
    assert list(p.joints[-1].effort) == [0.02, 0.01], 'bad commands must not be applied'
    p.spin(0.25)
    st = p.status()
    vals = values_from_status(st)
    assert int(vals['commands_rejected']) >= 3
    assert p.odom[-1][1].header.stamp != p.odom[-10][1].header.stamp, 'the node keeps running'


def test_parameters_validated_at_start_and_at_runtime(probe):
    p = probe([Parameter('publish_rate_hz', value=-5.0),
               Parameter('robot.pendulum_com', value=0.5),      # beyond the radius
               Parameter('initial.position', value=[0.5, -0.25])])
    assert p.plant.get_parameter('publish_rate_hz').value == 200.0, (
        'an out-of-range rate falls back to the documented default')
    p.wait_for_odom()
    pose = p.odom[-1][1].pose.pose
    assert (pose.position.x, pose.position.y) == (0.5, -0.25), 'initial state from parameters'
    bad = p.plant.set_parameters([Parameter('command_timeout_s', value=-1.0)])[0]
    assert not bad.successful and 'command_timeout_s' in bad.reason
    ro = p.plant.set_parameters([Parameter('publish_rate_hz', value=100.0)])[0]
    assert not ro.successful, 'rates are read-only at run time'
    ok = p.plant.set_parameters([Parameter('robot.shell_radius', value=0.2)])[0]
    assert ok.successful
    p.odom.clear()
    p.spin(0.2)
    assert p.odom[-1][1].pose.pose.position.z == pytest.approx(0.2), (
        'a new radius raises the centre of the shell')


def test_refused_parameters_are_an_error_line_and_an_error_diagnostic(probe, capfd):
    """docs/operation.md: a refused change is one ERROR line and an ERROR diagnostic."""
    p = probe()
    p.wait_for_odom()
    assert p.status().level == DiagnosticStatus.OK
    capfd.readouterr()
    for name, value in (('command_timeout_s', -1.0), ('robot.pendulum_com', 0.5),
                        ('drive_stop.brake.max_lean_rad', 3.0)):
        assert not p.plant.set_parameters([Parameter(name, value=value)])[0].successful
        st = p.status()
        assert st.level == DiagnosticStatus.ERROR and name in st.message, st.message
        assert p.status().level == DiagnosticStatus.OK, 'reported once, the node is fine'
    p.spin(0.1)
    err = capfd.readouterr().err
    lines = [line for line in err.splitlines() if 'parameter change refused' in line]
    assert len(lines) == 3 and all('[ERROR]' in line for line in lines), err


def test_actuator_parameters_limit_the_applied_torque(probe):
    p = probe([Parameter('actuator.stall_torque', value=0.5),
               Parameter('command_timeout_s', value=5.0)])
    for name, _tp, default, _spec in iter_specs(ActuatorParams):
        assert p.plant.has_parameter(f'actuator.{name}'), f'actuator.{name} is not declared'
        if name != 'stall_torque':
            assert p.plant.get_parameter(f'actuator.{name}').value == default
    p.wait_for_odom()
    p.spin(0.3, command=effort_to_msg([2.0, 0.0]))
    effort = list(p.joints[-1].effort)
    assert 0.0 < effort[0] <= 0.5 and effort[1] == 0.0, (
        f'effort {effort}: joint_states must carry the torque the 0.5 N m motor applied, not '
        'the 2 N m command')
    vals = values_from_status(p.status())
    assert vals['actuator_limited'] == 'true' and int(vals['actuator_limited_ticks']) >= 10
    bad = p.plant.set_parameters([Parameter('actuator.no_load_speed', value=-3.0)])[0]
    assert not bad.successful and 'no_load_speed' in bad.reason
    assert p.plant.get_parameter('actuator.no_load_speed').value == 50.0, 'last good kept'
    ok = p.plant.set_parameters([Parameter('actuator.enabled', value=False)])[0]
    assert ok.successful
    p.spin(0.2, command=effort_to_msg([0.05, 0.0]))
    assert list(p.joints[-1].effort) == [0.05, 0.0], 'ideal motors apply the command'
    assert values_from_status(p.status())['actuator_limited'] == 'false'


def test_publish_clock_mode_drives_simulated_time(probe):
    p = probe([Parameter('publish_clock', value=True),
               Parameter('real_time_factor', value=0.5)])
    p.wait_for_odom()
    p.clock.clear()
    p.odom.clear()
    t0 = time.monotonic()
    p.spin(1.5)
    wall = time.monotonic() - t0
    clocks = np.array([stamp_to_ns(c.clock) for c in p.clock])
    assert np.all(np.diff(clocks) == 5 * MS), '/clock advances by exactly one period per tick'
    sim = (clocks[-1] - clocks[0]) / 1e9
    # A simulator that drives the clock never runs faster than asked; on a starved machine it
    # runs slower (every tick still advances one period) and says so in its diagnostics.
    assert 0.2 * wall < sim <= 0.5 * wall * 1.05, (
        f'real_time_factor 0.5: {sim:.2f} s simulated in {wall:.2f} s')
    achieved = float(values_from_status(p.status())['real_time_factor_achieved'])
    assert 0.2 < achieved <= 0.5 * 1.05, f'reported real_time_factor_achieved {achieved}'
    stamps = np.array([stamp_to_ns(m.header.stamp) for _, m in p.odom])
    assert np.all(stamps % (5 * MS) == 0) and np.all(np.diff(stamps) == 5 * MS), (
        'odom is stamped with the simulated time of each tick')
    assert abs(int(stamps[-1]) - int(clocks[-1])) <= 5 * MS


def test_lockstep_waits_for_the_controller(probe):
    p = probe([Parameter('publish_clock', value=True), Parameter('lockstep', value=True),
               Parameter('lockstep_timeout_s', value=0.5),
               Parameter('real_time_factor', value=2.0)])
    p.wait_for_odom()
    p.clock.clear()
    p.spin(0.3)
    assert len(p.clock) <= 1, 'without a controller the simulated time waits (for 0.5 s)'
    p.spin(0.5)
    assert len(p.clock) >= 1, 'after lockstep_timeout_s it advances anyway'
    # A controller that answers every state: one step per answer, none lost or doubled.
    p.clock.clear()
    p.odom.clear()
    end = time.monotonic() + 1.0
    answered = 0
    while time.monotonic() < end:
        p.executor.spin_once(timeout_sec=0.002)
        if len(p.odom) > answered:
            answered = len(p.odom)
            p.cmd.publish(effort_to_msg([0.01, 0.0]))
    clocks = np.array([stamp_to_ns(c.clock) for c in p.clock])
    assert len(clocks) > 20 and np.all(np.diff(clocks) == 5 * MS)
    assert len(clocks) <= answered + 1, (
        f'{len(clocks)} steps for {answered} answers: lockstep must never run ahead')
    vals = values_from_status(p.status())
    assert int(vals['lockstep_start_waits']) >= 1, 'the wait before any command is counted'
    assert int(vals['lockstep_timeouts']) == 0, (
        'no step of an answering controller was lost: no lockstep timeout')


def _lockstep(*extra):
    return [Parameter('publish_clock', value=True), Parameter('lockstep', value=True),
            Parameter('real_time_factor', value=2.0), *extra]


def _spin_until(p, condition, timeout=60.0, command=None):
    """
    Spin until ``condition()``; answer every state with ``command`` (a message) if given.

    Returns the number of commands published.
    """
    end = time.monotonic() + timeout
    answered = len(p.odom)
    sent = 0
    while time.monotonic() < end and not condition():
        p.executor.spin_once(timeout_sec=0.005)
        if command is not None and len(p.odom) > answered:
            answered = len(p.odom)
            p.cmd.publish(command)
            sent += 1
    assert condition(), f'not within {timeout} s'
    return sent


def test_lockstep_command_watchdog_runs_on_simulated_time(probe):
    """
    A loaded machine delays the plant, not the simulated time: the command is never stale.

    Each answer comes 0.15 s of wall time after its state, and the plant then stalls 0.25 s
    before its next step (another process has the core), both more than command_timeout_s =
    0.1 s; in simulated time the command is never late. On wall time the watchdog fired ('no
    effort_cmd for 0.1 s', zero torque) although every step had its command.
    """
    p = probe(_lockstep(Parameter('command_timeout_s', value=0.1)))
    p.wait_for_odom()
    cmd = effort_to_msg([0.02, 0.0])
    answered = 0
    for _ in range(8):
        _spin_until(p, lambda: len(p.odom) > answered, timeout=10.0)
        answered = len(p.odom)
        p.spin(0.15)                                 # a late answer, in wall time
        p.cmd.publish(cmd)
        _spin_until(p, lambda: p.plant._replied, timeout=10.0)
        time.sleep(0.25)                             # the plant's process stalls
    _spin_until(p, lambda: len(p.joints) >= answered + 1, timeout=10.0)
    efforts = [list(m.effort) for m in p.joints[2:]]
    assert all(e == [0.02, 0.0] for e in efforts), (
        f'applied {efforts}: every lockstep step had its command, none may be dropped')
    st = p.status()
    assert st.level == DiagnosticStatus.OK, st.message
    assert values_from_status(st)['drive_stop'] == 'off'


def _rolling_initial(v0):
    """Return the initial.* of a coast along +x at v0 [m/s] (pendulum still: q1_dot = -w)."""
    w = v0 / SphereParams().shell_radius
    return [Parameter('initial.omega', value=[0.0, w, 0.0]),
            Parameter('initial.q_dot', value=[-w, 0.0])]


def test_controller_lost_the_drive_stop_brakes_to_rest_and_hands_back(probe):
    """
    Lockstep, the robot rolling at 1 m/s: the controller stops answering.

    Zero torque would coast on at 1 m/s. The drive stop brakes within the bound of the brake
    limits: the command held for command_timeout_s, then v0^2/(2a) + 3 v0/p
    (core.drive_stop); the first command after rest takes the motors back (one that returns
    mid-brake takes them at once: the next test).
    """
    v0, timeout = 1.0, 0.1
    limits = BrakeLimits()
    # While this test answers, each step waits for its answer however loaded the machine
    # (a patient lockstep); when it goes silent, the wait expires after 0.2 s.
    patient, short = 30.0, 0.2
    p = probe(_lockstep(Parameter('command_timeout_s', value=timeout),
                        Parameter('lockstep_timeout_s', value=patient),
                        *_rolling_initial(v0)))
    p.wait_for_odom()
    zero = effort_to_msg([0.0, 0.0])
    sent = _spin_until(p, lambda: stamp_to_ns(p.odom[-1][1].header.stamp) >= 300 * MS,
                       command=zero)
    # Silence from here: once every answer sent is in (a late one would be a fresh command
    # that ends the stop, and a second stop would follow), the wait expires after 0.2 s.
    _spin_until(p, lambda: p.plant._watchdog.count >= sent)
    p.plant.set_parameters([Parameter('lockstep_timeout_s', value=short)])
    last = p.odom[-1][1]
    x_lost = last.pose.pose.position.x
    t_lost = stamp_to_ns(last.header.stamp) / 1e9
    assert x_lost > 0.25, 'the robot coasts at 1 m/s while the controller sends zero torque'

    def phase():
        return values_from_status(p.status())['drive_stop']
    _spin_until(p, lambda: phase() == 'braking', timeout=30.0)
    st = p.status()
    assert st.level == DiagnosticStatus.ERROR and st.message.startswith(
        'controller lost: drive safe stop: braking to rest'), st.message
    assert values_from_status(st)['lockstep_suspended'] == 'true'
    assert int(values_from_status(st)['lockstep_timeouts']) >= 1, (
        'a wait that expired after commands had come is a lockstep timeout')
    # Silence on: at rest, holding.
    _spin_until(p, lambda: phase() == 'holding', timeout=60.0)
    p.spin(0.5)
    last = p.odom[-1][1]
    x_rest = last.pose.pose.position.x
    t_rest = stamp_to_ns(last.header.stamp) / 1e9
    a, rate = limits.max_deceleration_mps2, limits.response_rate
    bound = v0 * (timeout + 0.01) + v0 ** 2 / (2 * a) + 3 * v0 / rate
    moved = x_rest - x_lost
    print(f'controller lost at {v0} m/s: {moved:.3f} m to rest (bound {bound:.3f} m), '
          f'{t_rest - t_lost:.2f} s simulated; a coast: {v0 * (t_rest - t_lost):.2f} m')
    assert 0.0 < moved <= bound, f'{moved:.3f} m after the loss, bound {bound:.3f} m'
    assert moved < 0.5 * v0 * (t_rest - t_lost), (
        f'{moved:.3f} m in {t_rest - t_lost:.2f} s: far below the coast')
    twist = last.twist.twist.linear
    assert math.hypot(twist.x, twist.y) < 0.01, 'at rest'
    assert max(abs(v) for v in p.joints[-1].velocity) < 0.05, 'the pendulum hangs still'
    st = p.status()
    assert st.level == DiagnosticStatus.ERROR and 'at rest, holding' in st.message
    assert int(values_from_status(st)['drive_stops']) == 1
    # Commands back after rest: the controller has the motors again. (The plant simulates
    # on without waiting until the first command arrives; from then on each step waits.)
    p.plant.set_parameters([Parameter('lockstep_timeout_s', value=patient)])
    cmd = effort_to_msg([0.01, 0.0])
    _spin_until(p, lambda: not p.plant._drive.active, command=cmd)
    back_ns = p.plant._t_ns
    _spin_until(p, lambda: stamp_to_ns(p.joints[-1].header.stamp) > back_ns + 5 * 5 * MS,
                command=cmd)
    after = [m for m in p.joints if stamp_to_ns(m.header.stamp) > back_ns]
    assert len(after) >= 5 and all(list(m.effort) == [0.01, 0.0] for m in after), (
        'every step after the hand-back applies the fresh command')
    st = p.status()
    assert values_from_status(st)['drive_stop'] == 'off' and st.level == DiagnosticStatus.OK
    assert int(values_from_status(st)['drive_stops']) == 1, 'no second stop'


def test_installed_config_applies_to_a_namespaced_plant(probe, tmp_path):
    share = Path(get_package_share_directory('ros_sphere_robot'))
    installed = share / 'config' / 'plant_sim.yaml'
    assert installed.is_file(), 'config/plant_sim.yaml must be installed (bootstrap.sh)'
    custom = tmp_path / 'plant.yaml'
    custom.write_text(installed.read_text().replace('robot.shell_radius: 0.1',
                                                    'robot.shell_radius: 0.15'))
    p = probe(ns='/robot7', cli_args=['--ros-args', '--params-file', str(custom)])
    assert p.plant.get_parameter('robot.shell_radius').value == 0.15, (
        "'/**/plant_sim' must match a plant in any namespace")
    assert p.plant.get_parameter('publish_rate_hz').value == 200.0


def _parameter_rows(groups):
    """Return the documentation rows of the parameters of ``(prefix, dataclass)`` groups."""
    def fmt(v):
        if isinstance(v, bool):
            return 'true' if v else 'false'
        if isinstance(v, float):
            return f'{v:g}'
        if isinstance(v, tuple):
            return '[' + ', '.join(f'{float(x):g}' for x in v) + ']'
        return f"'{v}'" if isinstance(v, str) else str(v)

    def span(spec):
        if spec.choices:
            return ', '.join(spec.choices)
        if spec.low is None and spec.high is None:
            return ''
        return (f'[{fmt(spec.low) if spec.low is not None else "-inf"}, '
                f'{fmt(spec.high) if spec.high is not None else "inf"}]')

    return [f'| `{prefix}{name}` | {fmt(default)} | '
            f"{spec.unit if spec.unit not in ('-', '') else ''} | {span(spec)} | "
            f"{'yes' if spec.read_only else ''} | {spec.description} |"
            for prefix, cls in groups for name, _tp, default, spec in iter_specs(cls)]


def test_interface_doc_lists_every_parameter_with_its_default():
    doc = (Path(__file__).resolve().parents[2] / 'docs' / 'interfaces_plant_controller.md')
    lines = doc.read_text().splitlines()
    # The node dataclasses row by row; the core ones (their owners tune the defaults) by name.
    own = _parameter_rows([('', PlantSimParams), ('initial.', InitialState),
                           ('drive_stop.', DriveStopParams), ('', FatControllerParams)])
    core = _parameter_rows([('robot.', SphereParams), ('perturbation.', Perturbations),
                            ('actuator.', ActuatorParams), ('controller.', ControllerParams)])
    missing = [row for row in own if row not in lines]
    missing += [row for row in core
                if not any(line.startswith(row.split(' | ')[0] + ' | ') for line in lines)]
    assert not missing, ('docs/interfaces_plant_controller.md is out of date; rows to paste:\n'
                         + '\n'.join(missing))


def test_the_drive_stop_survives_process_stalls_on_wall_clock(probe):
    """
    The controller is lost while the robot rolls at 1 m/s, and the plant process stalls.

    Every stall longer than max_catch_up_s (0.25 s) is integrated in one tick: the drive's
    brake must still bring the robot to rest, braking in publication periods from the state
    it reaches (one torque held over the whole catch-up diverged: a blow-up).
    """
    p = probe(_rolling_initial(1.0) + [Parameter('command_timeout_s', value=0.1)])
    p.wait_for_odom()
    p.spin(0.3, command=effort_to_msg([0.0, 0.0]))        # a controller, then none
    for _ in range(30):                                    # 30 stalls of 0.3 s, each caught up
        time.sleep(0.3)
        p.spin(0.02)
    st = p.status()
    vals = values_from_status(st)
    assert 'simulation' not in st.message or 'stopped' not in st.message, st.message
    assert vals['drive_stop'] in ('braking', 'holding'), (st.message, vals)
    p.spin(3.0)
    st = p.status()
    assert not st.message.startswith('simulation stopped'), st.message
    assert values_from_status(st)['drive_stop'] == 'holding', st.message
    twist = p.odom[-1][1].twist.twist.linear
    assert math.hypot(twist.x, twist.y) < 0.05, 'braked to rest'


def test_a_controller_that_answers_again_mid_brake_gets_the_motors_at_once(probe):
    """The answering controller brakes itself (its supervisor saw the gap): no two brakes."""
    p = probe(_lockstep(Parameter('command_timeout_s', value=0.1),
                        Parameter('lockstep_timeout_s', value=0.2), *_rolling_initial(1.0)))
    p.wait_for_odom()
    zero = effort_to_msg([0.0, 0.0])
    _spin_until(p, lambda: stamp_to_ns(p.odom[-1][1].header.stamp) >= 300 * MS, command=zero)

    def phase():
        return values_from_status(p.status())['drive_stop']
    _spin_until(p, lambda: phase() == 'braking', timeout=30.0)
    push = effort_to_msg([0.05, 0.0])
    n = len(p.joints)
    _spin_until(p, lambda: len(p.joints) > n + 20, command=push)
    assert list(p.joints[-1].effort) == [0.05, 0.0], 'the returning command is applied'
    assert phase() == 'off'
