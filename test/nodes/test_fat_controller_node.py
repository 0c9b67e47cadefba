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
fat_controller node: watchdog, hold at rest, plans, bad input, parameters, simulated time.

The last test starts plant_sim and fat_controller as separate processes and checks their
achieved rates and that the closed loop holds the robot at rest.
"""

import math
import os
from pathlib import Path
import re
import signal
import subprocess
import time

from ament_index_python.packages import get_package_prefix
from diagnostic_msgs.msg import DiagnosticArray, DiagnosticStatus
from nav_msgs.msg import Odometry
import numpy as np
import pytest
from rclpy.exceptions import ParameterNotDeclaredException
from rclpy.executors import SingleThreadedExecutor
from rclpy.node import Node
from rclpy.parameter import Parameter

from ros_sphere_robot.adapters.diagnostics import values_from_status
from ros_sphere_robot.adapters.paths import ns_to_stamp
from ros_sphere_robot.adapters.qos import (COMMAND_QOS, DIAGNOSTICS_QOS, LATCHED_QOS, MODE_QOS,
                                           STATE_QOS)
from ros_sphere_robot.adapters.state import (effort_from_msg, joint_state_from_state,
                                             odometry_from_state)
from ros_sphere_robot.adapters.trajectory import (trajectory_to_joint_trajectory,
                                                  trajectory_to_shell_trajectory)
from ros_sphere_robot.core.model import SphereParams, SphereState
from ros_sphere_robot.core.reference import ReferenceArrays
from ros_sphere_robot.nodes.fat_controller_node import FatControllerNode

from rosgraph_msgs.msg import Clock
from sensor_msgs.msg import JointState
from std_msgs.msg import Float64MultiArray, String
from std_srvs.srv import Trigger
from trajectory_msgs.msg import JointTrajectory, MultiDOFJointTrajectory

pytestmark = pytest.mark.ros
PKG = 'ros_sphere_robot'
R = SphereParams().shell_radius


# The probe publishes states from a wall-clock loop at about 100 Hz, irregularly on a loaded
# machine: the supervisor would (rightly) stop such a loop. Tests of the node's other logic
# disarm its rules (a 0.2 m step of the reference is a tracking fault to it); the supervisor's
# own tests below drive it with exact stamps.
SUPERVISOR_OFF = [Parameter('supervisor.min_rate_hz', value=0.1),
                  Parameter('supervisor.degraded_rate_hz', value=0.1),
                  Parameter('supervisor.max_gap_s', value=60.0),
                  Parameter('supervisor.max_state_age_s', value=60.0),
                  Parameter('supervisor.late_periods_limit', value=100000),
                  Parameter('supervisor.position_error_limit_m', value=100.0),
                  Parameter('supervisor.saturation_time_limit_s', value=60.0)]


class Rig:
    """The controller in-process, plus a probe that plays the plant and the planner."""

    def __init__(self, ctx, overrides=(), ns='/ctrl_test', supervised=False):
        self.ctrl = FatControllerNode(
            context=ctx, namespace=ns,
            parameter_overrides=([] if supervised else SUPERVISOR_OFF) + list(overrides))
        self.node = Node('probe', context=ctx, namespace=ns)
        self.cmds, self.diag = [], []
        self.node.create_subscription(Float64MultiArray, 'effort_cmd',
                                      lambda m: self.cmds.append(effort_from_msg(m)),
                                      COMMAND_QOS)
        self.node.create_subscription(DiagnosticArray, 'diagnostics', self.diag.append,
                                      DIAGNOSTICS_QOS)
        self.odom = self.node.create_publisher(Odometry, 'odom', STATE_QOS)
        self.joints = self.node.create_publisher(JointState, 'joint_states', STATE_QOS)
        self.jtraj = self.node.create_publisher(JointTrajectory, 'planned_trajectory',
                                                LATCHED_QOS)
        self.straj = self.node.create_publisher(MultiDOFJointTrajectory,
                                                'planned_shell_trajectory', LATCHED_QOS)
        self.clock = self.node.create_publisher(Clock, '/clock', 10)
        self.executor = SingleThreadedExecutor(context=ctx)
        self.executor.add_node(self.ctrl)
        self.executor.add_node(self.node)
        self.state = None

    def publish_state(self):
        stamp = self.node.get_clock().now().to_msg()
        self.odom.publish(odometry_from_state(self.state, stamp, R))
        self.joints.publish(joint_state_from_state(self.state, [0.0, 0.0], stamp))

    def spin(self, seconds, state_period=0.01):
        end = time.monotonic() + seconds
        next_state = 0.0
        while time.monotonic() < end:
            if self.state is not None and time.monotonic() >= next_state:
                self.publish_state()
                next_state = time.monotonic() + state_period
            self.executor.spin_once(timeout_sec=0.002)

    def status(self):
        self.ctrl._diagnostics.publish()
        self.spin(0.05)
        return self.diag[-1].status[0]

    def close(self):
        self.executor.shutdown()
        self.node.destroy_node()
        self.ctrl.destroy_node()


@pytest.fixture
def rig(ros_context):
    made = []

    def make(*args, **kwargs):
        made.append(Rig(ros_context, *args, **kwargs))
        return made[-1]

    yield make
    for r in made:
        r.close()


def _rest_plan(x, y, start_ns, duration=1.0):
    """Messages of a plan that rests at (x, y) for ``duration`` (pendulum hanging)."""
    rest = SphereState.at_rest(x, y)
    t = np.array([0.0, duration])
    two = np.ones((2, 1))
    arrays = ReferenceArrays(t=t, position=two * rest.position, quaternion=two * rest.quaternion,
                             omega=np.zeros((2, 3)), omega_dot=np.zeros((2, 3)),
                             q=two * rest.q, q_dot=np.zeros((2, 2)), q_ddot=np.zeros((2, 2)),
                             tau_ff=np.zeros((2, 2)), residual=np.zeros((2, 3)),
                             segment=np.zeros(2, dtype=np.int64))
    return (trajectory_to_joint_trajectory(arrays, start_ns),
            trajectory_to_shell_trajectory(arrays, start_ns, R))


def test_without_state_it_commands_zero_torque_and_reports_an_error(rig):
    r = rig()
    end = time.monotonic() + 10.0
    while len(r.cmds) < 5 and time.monotonic() < end:
        r.spin(0.05)
    assert len(r.cmds) >= 5, 'without state the watchdog still publishes effort_cmd'
    assert all(np.all(c == 0.0) for c in r.cmds), 'no state: zero torque'
    st = r.status()
    assert st.level == DiagnosticStatus.ERROR and 'stale' in st.message


def test_holds_at_rest_then_drops_to_zero_when_the_state_goes_stale(rig):
    r = rig([Parameter('state_timeout_s', value=0.1)])
    r.state = SphereState.at_rest(0.3, -0.2)
    r.spin(0.5)
    assert np.all(np.abs(r.cmds[-1]) < 1e-9), (
        'at rest at the hold position with the pendulum hanging, no torque is needed')
    st = r.status()
    assert st.level == DiagnosticStatus.OK and 'holding' in st.message, st.message
    # The pendulum knocked by 0.2 rad: the controller must act (within its torque limit).
    r.state = SphereState(position=[0.3, -0.2], q=[0.2, 0.0])
    r.spin(0.3)
    tau = r.cmds[-1]
    limit = r.ctrl.get_parameter('controller.torque_limit').value
    assert 1e-3 < abs(tau[0]) <= limit + 1e-12 and abs(tau[1]) < 1e-6, (
        f'a pitch disturbance needs a tau1 response only, got {tau}')
    r.state = None                   # the plant goes silent
    r.spin(0.4)
    assert np.all(r.cmds[-1] == 0.0), 'stale state: zero torque'
    st = r.status()
    assert st.level == DiagnosticStatus.ERROR and 'stale' in st.message
    vals = values_from_status(st)
    assert vals['reference'] == 'none', 'the hold is dropped with the state: re-captured later'


def test_state_triggered_mode_still_zeroes_torque_when_the_state_goes_stale(rig):
    r = rig([Parameter('trigger_on_state', value=True), Parameter('state_timeout_s', value=0.1)])
    r.state = SphereState(position=[0.3, -0.2], q=[0.2, 0.0])
    r.spin(0.3)
    assert r.cmds and abs(r.cmds[-1][0]) > 1e-3, 'one command per state while it arrives'
    n = len(r.cmds)
    r.state = None                   # the plant goes silent: no more triggers
    r.spin(0.4)
    assert len(r.cmds) > n and np.all(r.cmds[-1] == 0.0), (
        'without a periodic timer the watchdog must still command zero torque')
    st = r.status()
    assert st.level == DiagnosticStatus.ERROR and 'stale' in st.message, st.message


def test_state_triggered_mode_updates_once_per_state_on_its_odom_and_joint_states(rig):
    """
    One command per state, computed when both halves are in.

    odom first (as the plant sends it): taken at the joint_states, no wait. A source that
    sends joint_states first: each state is answered when its late odom comes; after three
    such states odom gets its own callback, and from then on either order gives exactly one
    update per pair.
    """
    r = rig([Parameter('trigger_on_state', value=True), Parameter('state_timeout_s', value=30.0)])
    state = SphereState(position=[0.3, -0.2], q=[0.2, 0.0])

    def spin_for(seconds):
        end = time.monotonic() + seconds
        while time.monotonic() < end:
            r.executor.spin_once(timeout_sec=0.002)

    def updates():  # the watchdog's zero commands (no state yet) are not updates
        return sum(1 for c in r.cmds if abs(c[0]) > 1e-3)

    def pair(k):
        stamp = ns_to_stamp(t0_ns + k * 5_000_000)
        return odometry_from_state(state, stamp, R), joint_state_from_state(state, [0.0, 0.0],
                                                                            stamp)

    spin_for(0.3)
    t0_ns = r.node.get_clock().now().nanoseconds
    for k in range(3):
        odom, joints = pair(k)
        n = updates()
        r.odom.publish(odom)
        spin_for(0.15)
        assert updates() == n, 'odom alone: no update'
        r.joints.publish(joints)
        spin_for(0.15)
        assert updates() == n + 1, f'state {k}: exactly one update, at its joint_states'
    values = values_from_status(r.status())
    assert (values['odom_waits'], values['odom_misses']) == ('0', '0')

    def spin_until(condition, timeout_s=10.0):
        end = time.monotonic() + timeout_s
        while not condition() and time.monotonic() < end:
            r.executor.spin_once(timeout_sec=0.002)
        return condition()

    for k in range(3, 6):
        odom, joints = pair(k)
        n = updates()
        r.joints.publish(joints)
        spin_for(0.15)
        assert updates() == n, 'joint_states alone: no update'
        r.odom.publish(odom)
        # answered when its odom comes, even late (a lockstep plant waits for this answer)
        assert spin_until(lambda: updates() == n + 1), f'state {k}: its late odom is answered'
        spin_for(0.05)
        assert updates() == n + 1, f'state {k}: exactly one update'
    assert values_from_status(r.status())['odom_misses'] == '3'
    spin_for(0.5)                       # the new odom subscription matches
    for k in range(6, 10):
        odom, joints = pair(k)
        n = updates()
        first, second = ((r.joints, joints), (r.odom, odom)) if k % 2 == 0 else \
            ((r.odom, odom), (r.joints, joints))
        first[0].publish(first[1])
        spin_for(0.15)
        assert updates() == n, 'half a state (either half): no update yet'
        second[0].publish(second[1])
        spin_for(0.15)
        assert updates() == n + 1, f'state {k}: exactly one update for the pair'


def test_follows_a_planned_trajectory_and_refuses_a_broken_one(rig):
    # the 0.2 m step of the reference is on purpose here: a plan that far is not refused
    r = rig([Parameter('max_plan_offset_m', value=0.5)])
    r.state = SphereState.at_rest(0.0, 0.0)
    r.spin(0.3)
    start = r.node.get_clock().now().nanoseconds
    j, s = _rest_plan(0.0, 0.0, start)
    r.jtraj.publish(j)
    r.straj.publish(s)
    r.spin(0.3)
    st = r.status()
    assert 'tracking' in st.message, st.message
    assert np.all(np.abs(r.cmds[-1]) < 1e-9), 'on the plan at rest: no torque'
    # A plan that rests 0.2 m away along +x: the controller must start moving the robot.
    j, s = _rest_plan(0.2, 0.0, start + 1)
    r.jtraj.publish(j)
    r.straj.publish(s)
    r.spin(0.3)
    assert np.linalg.norm(r.cmds[-1]) > 1e-3, 'a position error must produce a torque'
    assert float(values_from_status(r.status())['position_error_m']) == pytest.approx(0.2)
    # A broken plan (NaN) is refused; the previous one is kept.
    j, s = _rest_plan(0.0, 0.0, start + 2)
    j.points[1].positions = [math.nan, 0.0]
    r.jtraj.publish(j)
    r.straj.publish(s)
    r.spin(0.3)
    st = r.status()
    assert st.level == DiagnosticStatus.WARN and 'rejected' in st.message
    assert float(values_from_status(st)['position_error_m']) == pytest.approx(0.2), (
        'the last good plan stays in force')


def test_bad_state_gives_zero_torque_and_an_error_and_the_node_recovers(rig):
    r = rig()
    r.state = SphereState.at_rest(0.0, 0.0)
    r.spin(0.2)
    bad = JointState(name=['pendulum_q1'], position=[0.0], velocity=[0.0])
    end = time.monotonic() + 0.3
    while time.monotonic() < end:    # a fresh but malformed state stream
        bad.header.stamp = r.node.get_clock().now().to_msg()
        r.joints.publish(bad)
        r.odom.publish(odometry_from_state(r.state, bad.header.stamp, R))
        for _ in range(4):
            r.executor.spin_once(timeout_sec=0.002)
    r.ctrl._diagnostics.publish()
    r.state = None
    r.spin(0.05)
    st = r.diag[-1].status[0]
    assert st.level == DiagnosticStatus.ERROR and 'pendulum_q2' in st.message, st.message
    assert np.all(r.cmds[-1] == 0.0)
    r.state = SphereState.at_rest(0.0, 0.0)
    r.spin(0.2)
    assert r.status().level == DiagnosticStatus.OK, 'good state again: control resumes'


def test_parameters_validated_at_start_and_at_runtime(rig):
    r = rig([Parameter('rate_hz', value=1e6), Parameter('controller.torque_limit', value=0.01)])
    assert r.ctrl.get_parameter('rate_hz').value == 200.0, 'out of range: the default rate'
    r.state = SphereState(q=[0.5, 0.3])
    r.spin(0.3)
    assert np.max(np.abs(r.cmds[-1])) == pytest.approx(0.01), 'torques saturate at the limit'
    bad = r.ctrl.set_parameters([Parameter('controller.torque_limit', value=-1.0)])[0]
    assert not bad.successful and 'torque_limit' in bad.reason
    ok = r.ctrl.set_parameters([Parameter('controller.torque_limit', value=0.02)])[0]
    assert ok.successful
    r.spin(0.2)
    assert np.max(np.abs(r.cmds[-1])) == pytest.approx(0.02), 'the new limit is in force'
    bad = r.ctrl.set_parameters([Parameter('controller.model.pendulum_com', value=0.5)])[0]
    assert not bad.successful, 'a model with the pendulum outside the shell is refused'


def test_refused_parameters_are_an_error_line_and_an_error_diagnostic(rig, capfd):
    """docs/operation.md: a refused change is one ERROR line and an ERROR diagnostic."""
    r = rig()
    r.state = SphereState.at_rest()
    r.spin(0.2)
    assert r.status().level == DiagnosticStatus.OK
    capfd.readouterr()
    for name, value in (('controller.torque_limit', -1.0),
                        ('controller.model.pendulum_com', 0.5)):
        assert not r.ctrl.set_parameters([Parameter(name, value=value)])[0].successful
        st = r.status()
        assert st.level == DiagnosticStatus.ERROR and name in st.message, st.message
        assert r.status().level == DiagnosticStatus.OK, 'reported once, the node is fine'
    with pytest.raises(ParameterNotDeclaredException, match='no_such_gain'):
        r.ctrl.set_parameters([Parameter('controller.no_such_gain', value=1.0)])
    assert 'no_such_gain' in r.status().message
    r.spin(0.1)
    err = capfd.readouterr().err
    lines = [line for line in err.splitlines() if 'parameter change refused' in line]
    assert len(lines) == 3 and all('[ERROR]' in line for line in lines), err
    assert r.ctrl.get_parameter('controller.torque_limit').value == 1.5, 'last good kept'


def test_timer_follows_simulated_time(rig):
    r = rig([Parameter('use_sim_time', value=True), Parameter('trigger_on_state', value=False)])
    r.spin(0.3)
    assert not r.cmds, 'with use_sim_time and no /clock, time stands still: no ticks'
    for k in range(1, 41):           # 0.2 s of simulated time in 5 ms steps
        r.clock.publish(Clock(clock=ns_to_stamp(k * 5_000_000)))
        r.spin(0.01)
    assert len(r.cmds) == pytest.approx(40, abs=3), (
        f'{len(r.cmds)} commands for 0.2 s of simulated time at 200 Hz')


def test_state_triggered_update_takes_the_state_time_when_the_clock_lags(rig):
    """/clock arriving a step after the state it stamps must not bend the 5 ms period."""
    r = rig([Parameter('use_sim_time', value=True), Parameter('trigger_on_state', value=True),
             Parameter('state_timeout_s', value=30.0)])
    state = SphereState(position=[0.3, -0.2], q=[0.2, 0.0])
    for k in range(1, 81):
        t_ns = 1_000_000_000 + k * 5_000_000
        lag = 5_000_000 if k % 2 else 0          # every other state: the clock one step behind
        r.clock.publish(Clock(clock=ns_to_stamp(t_ns - lag)))
        r.executor.spin_once(timeout_sec=0.01)
        stamp = ns_to_stamp(t_ns)
        n = len(r.cmds)
        r.odom.publish(odometry_from_state(state, stamp, R))
        r.joints.publish(joint_state_from_state(state, [0.0, 0.0], stamp))
        end = time.monotonic() + 1.0
        while len(r.cmds) == n and time.monotonic() < end:
            r.executor.spin_once(timeout_sec=0.002)
    values = values_from_status(r.status())
    assert float(values['control_rate_hz']) == pytest.approx(200.0, rel=1e-6)
    assert float(values['control_period_error_max_ms']) < 1e-6, values
    assert float(values['control_max_gap_periods']) == pytest.approx(1.0)


@pytest.fixture
def processes():
    procs = []

    def start(exe, ns, *ros_args):
        path = Path(get_package_prefix(PKG)) / 'lib' / PKG / exe
        procs.append(subprocess.Popen([str(path), '--ros-args', '-r', f'__ns:={ns}', *ros_args],
                                      stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL))
        return procs[-1]

    yield start
    for proc in procs:
        proc.send_signal(signal.SIGINT)
    for proc in procs:
        try:
            proc.wait(timeout=10)
        except subprocess.TimeoutExpired:
            proc.kill()
            proc.wait()


def test_plant_and_controller_processes_hold_the_robot_at_their_rates(ros_context, processes):
    """
    The two real executables on wall-clock time: one command per state, the robot held.

    What holds under any load is asserted: the controller answers each state once (it computes
    on the state's arrival), and the robot stays where it started (holding at rest needs no
    motion). The rates themselves are the business of ``bench/bench_stack.py``.
    """
    ns = f'/loop_{os.getpid()}'
    processes('plant_sim', ns, '-p', 'initial.position:=[0.1, 0.0]')
    processes('fat_controller', ns, '-p', 'diagnostics_rate_hz:=2.0')
    node = Node('loop_probe', context=ros_context, namespace=ns)
    cmds, odom, diag = [], [], []
    node.create_subscription(Float64MultiArray, 'effort_cmd',
                             lambda m: cmds.append(time.monotonic()), COMMAND_QOS)
    node.create_subscription(Odometry, 'odom', lambda m: odom.append(m), STATE_QOS)
    node.create_subscription(DiagnosticArray, 'diagnostics', diag.append, DIAGNOSTICS_QOS)
    executor = SingleThreadedExecutor(context=ros_context)
    executor.add_node(node)
    try:
        end = time.monotonic() + 120.0
        while (len(cmds) < 200 or len(odom) < 200) and time.monotonic() < end:
            executor.spin_once(timeout_sec=0.05)
        assert len(cmds) >= 200 and len(odom) >= 200, 'the processes did not start'
        cmds.clear()
        odom.clear()
        end = time.monotonic() + 5.0
        while time.monotonic() < end:
            executor.spin_once(timeout_sec=0.05)
    finally:
        executor.shutdown()
        node.destroy_node()
    ctrl = [d.status[0] for d in diag if 'fat_controller' in d.status[0].name]
    vals = values_from_status(ctrl[-1])
    assert vals['trigger'] == 'joint_states', 'computing on each state is the default'
    assert len(cmds) == pytest.approx(len(odom), rel=0.1, abs=5), (
        f'{len(cmds)} commands for {len(odom)} states in 5 s: one answer per state; {vals}')
    pos = odom[-1].pose.pose.position
    assert math.hypot(pos.x - 0.1, pos.y) < 0.01, (
        f'holding at rest: the robot must stay at (0.1, 0), it is at ({pos.x:.4f}, {pos.y:.4f})')


def _drive(r, state, t0_ns, period_ns, count, modes):
    """Publish ``count`` states ``period_ns`` apart on simulated time; wait for each answer."""
    t_ns = t0_ns
    for _ in range(count):
        t_ns += period_ns
        r.clock.publish(Clock(clock=ns_to_stamp(t_ns)))
        stamp = ns_to_stamp(t_ns)
        n = len(r.cmds)
        r.odom.publish(odometry_from_state(state, stamp, R))
        r.joints.publish(joint_state_from_state(state, [0.0, 0.0], stamp))
        end = time.monotonic() + 2.0
        while len(r.cmds) == n and time.monotonic() < end:
            r.executor.spin_once(timeout_sec=0.002)
    for _ in range(5):
        r.executor.spin_once(timeout_sec=0.002)
    return t_ns


# The probe puts the braked robot at rest elsewhere at once: a jump that is no discontinuity here.
TELEPORT = Parameter('supervisor.max_position_jump_m', value=100.0)


def _mode_rig(rig, *overrides):
    r = rig([Parameter('use_sim_time', value=True), Parameter('state_timeout_s', value=30.0),
             *overrides], supervised=True)
    modes = []
    r.node.create_subscription(String, 'control_mode', lambda m: modes.append(m.data),
                               MODE_QOS)
    return r, modes


def test_after_a_backlog_each_update_pairs_the_two_halves_of_one_state(rig):
    """Odom is taken oldest first, up to the joint_states in hand: never a newer one."""
    r = rig([Parameter('trigger_on_state', value=True), Parameter('state_timeout_s', value=30.0)])
    seen = []
    tick = r.ctrl._on_tick

    def recording_tick():
        seen.append((r.ctrl._odom_stamp_ns, r.ctrl._joints_stamp_ns))
        tick()
    r.ctrl._on_tick = recording_tick
    end = time.monotonic() + 0.3
    while time.monotonic() < end:
        r.executor.spin_once(timeout_sec=0.01)
    t0_ns = r.node.get_clock().now().nanoseconds
    stamps = [t0_ns + k * 5_000_000 for k in range(6)]
    for k, t_ns in enumerate(stamps):          # a backlog: six states before any spin
        state = SphereState(position=[0.3 + 0.01 * k, -0.2], q=[0.2, 0.0])
        r.odom.publish(odometry_from_state(state, ns_to_stamp(t_ns), R))
        r.joints.publish(joint_state_from_state(state, [0.0, 0.0], ns_to_stamp(t_ns)))
    end = time.monotonic() + 10.0
    while len(seen) < len(stamps) and time.monotonic() < end:
        r.executor.spin_once(timeout_sec=0.01)
    assert seen == [(t, t) for t in stamps], 'each update on the odom of its own stamp'


def test_states_before_the_clock_runs_wait_for_it_no_stall_stop(rig):
    """A restart in a simulated run: states come before /clock; no update, no 'stall' then."""
    r, modes = _mode_rig(rig)
    rest = SphereState.at_rest(0.2, 0.1)
    for k in range(20):                        # use_sim_time, no /clock yet: time is 0
        stamp = ns_to_stamp(3_000_000_000 + k * 5_000_000)
        r.odom.publish(odometry_from_state(rest, stamp, R))
        r.joints.publish(joint_state_from_state(rest, [0.0, 0.0], stamp))
        r.executor.spin_once(timeout_sec=0.01)
    end = time.monotonic() + 0.3
    while time.monotonic() < end:
        r.executor.spin_once(timeout_sec=0.01)
    assert not r.cmds, 'no time base yet: no update'
    # The clock starts (a lockstep plant sends /clock after the state and waits for the
    # answer): the waiting state is answered with no new state.
    r.clock.publish(Clock(clock=ns_to_stamp(3_100_000_000)))
    end = time.monotonic() + 10.0
    while not r.cmds and time.monotonic() < end:
        r.executor.spin_once(timeout_sec=0.002)
    assert len(r.cmds) == 1, 'the state that came before the clock is answered once'
    _drive(r, rest, 3_100_000_000, 5_000_000, 60, modes)
    assert len(r.cmds) >= 60
    assert not [m for m in modes if m.startswith('stopping')], modes
    vals = values_from_status(r.status())
    assert int(vals['safe_stops']) == 0 and vals['mode'] == 'nominal', vals


def test_a_rate_drop_to_40_hz_brakes_to_a_reported_safe_stop_then_resumes(rig):
    """Supervisor in the node: a starved loop is stopped and reported, never left to diverge."""
    r, modes = _mode_rig(rig, TELEPORT)
    rolling = SphereState(position=[0.3, -0.2], omega=[0.0, 5.0, 0.0])   # 0.5 m/s along +x
    t = _drive(r, rolling, 1_000_000_000, 5_000_000, 60, modes)
    assert r.ctrl._mode.name == 'NOMINAL' and modes[-1] == 'nominal', modes
    t = _drive(r, rolling, t, 25_000_000, 30, modes)                     # 40 Hz for 0.75 s
    stops = [m for m in modes if m.startswith('stopping: ')]
    assert len(stops) == 1 and ('rate' in stops[0] or 'periods' in stops[0]), modes
    st = r.status()
    vals = values_from_status(st)
    assert st.level == DiagnosticStatus.ERROR and 'safe stop' in st.message, st.message
    assert vals['reference'] == 'brake' and int(vals['safe_stops']) == 1, vals
    # Back to 200 Hz, the robot at rest: stopped, then (timing healthy 1 s) resume once.
    rest = SphereState.at_rest(0.5, -0.2)
    _drive(r, rest, t, 5_000_000, 400, modes)
    assert f'stopped: {stops[0][len("stopping: "):]}' in modes, modes
    assert modes.count('resume') == 1, modes
    st = r.status()
    assert st.level == DiagnosticStatus.OK and 'holding' in st.message, st.message


def test_a_stall_of_200_ms_starts_a_safe_stop(rig):
    r, modes = _mode_rig(rig)
    state = SphereState.at_rest(0.0, 0.0)
    t = _drive(r, state, 1_000_000_000, 5_000_000, 60, modes)
    _drive(r, state, t + 200_000_000, 5_000_000, 2, modes)
    assert any(m.startswith('stopping: ') and 'stall' in m for m in modes), modes


def test_the_stop_service_brakes_and_refuses_plans_until_at_rest(rig):
    r, modes = _mode_rig(rig, TELEPORT)
    client = r.node.create_client(Trigger, 'stop')
    rolling = SphereState(position=[0.3, -0.2], omega=[0.0, 5.0, 0.0])
    t = _drive(r, rolling, 1_000_000_000, 5_000_000, 20, modes)
    future = client.call_async(Trigger.Request())
    end = time.monotonic() + 5.0
    while not future.done() and time.monotonic() < end:
        r.executor.spin_once(timeout_sec=0.01)
    assert future.result().success
    t = _drive(r, rolling, t, 5_000_000, 5, modes)
    assert any(m.startswith('stopping: stop requested') for m in modes), modes
    st = r.status()
    assert st.level == DiagnosticStatus.ERROR and values_from_status(st)['reference'] == 'brake'
    rest = SphereState.at_rest(0.4, -0.2)
    _drive(r, rest, t, 5_000_000, 300, modes)
    assert any(m.startswith('stopped: stop requested') for m in modes), modes
    assert 'resume' not in modes, 'a requested stop never resumes by itself'
    j, s = _rest_plan(0.4, -0.2, t, duration=5.0)   # still running when first used
    r.jtraj.publish(j)
    r.straj.publish(s)
    _drive(r, rest, t + 300 * 5_000_000, 5_000_000, 20, modes)
    assert 'tracking' in r.status().message, 'a new plan releases a requested stop at rest'


def _plan_at(r, x, y, start_ns, duration):
    j, s = _rest_plan(x, y, start_ns, duration)
    r.jtraj.publish(j)
    r.straj.publish(s)


def test_a_finished_latched_plan_is_not_executed_the_robot_is_held(rig):
    """A restarted controller reads the latched plan of a goal long reached: it holds."""
    r, modes = _mode_rig(rig)
    _plan_at(r, 0.4, -0.2, 200_000_000, 0.5)       # ended at t = 0.7 s, 0.45 m away
    here = SphereState.at_rest(0.0, 0.0)
    _drive(r, here, 1_000_000_000, 5_000_000, 100, modes)
    st = r.status()
    vals = values_from_status(st)
    assert vals['reference'] == 'hold' and 'ended' in st.message, st.message
    assert not any(m.startswith('stopping') for m in modes), modes
    refused = [m for m in modes if m.startswith('refused: ')]
    assert len(refused) == 1 and re.fullmatch(
        r'refused: plan 200000000: it ended [\d.]+ s before its first use \(a finished plan\)',
        refused[0]), modes
    assert max(abs(float(c[0])) + abs(float(c[1])) for c in r.cmds[-50:]) < 1e-9, (
        'held where it is: at rest with the pendulum hanging no torque is needed')


def test_a_live_plan_far_from_the_robot_is_refused_a_near_one_followed(rig):
    r, modes = _mode_rig(rig)
    here = SphereState.at_rest(0.0, 0.0)
    t = _drive(r, here, 1_000_000_000, 5_000_000, 20, modes)
    _plan_at(r, 0.5, 0.0, t, 10.0)                 # live, but 0.5 m from the robot
    t = _drive(r, here, t, 5_000_000, 20, modes)
    st = r.status()
    assert values_from_status(st)['reference'] == 'hold', st.message
    assert 'from the robot' in st.message and 'max_plan_offset_m' in st.message, st.message
    _plan_at(r, 0.02, 0.0, t + 1, 10.0)            # live and where the robot is: tracked
    _drive(r, here, t, 5_000_000, 20, modes)
    assert 'tracking' in r.status().message


def test_a_fresh_plan_that_reaches_the_controller_late_is_followed(rig):
    """Its reference moved on from the robot at its start: it is its own plan, not stale."""
    r, modes = _mode_rig(rig)
    here = SphereState.at_rest(0.0, 0.0)
    t = _drive(r, here, 2_000_000_000, 5_000_000, 20, modes)
    rest, there = SphereState.at_rest(0.0, 0.0), SphereState.at_rest(0.5, 0.0)
    two = np.ones((2, 1))
    arrays = ReferenceArrays(
        t=np.array([0.0, 1.0]), position=np.vstack([rest.position, there.position]),
        quaternion=two * rest.quaternion, omega=np.zeros((2, 3)), omega_dot=np.zeros((2, 3)),
        q=two * rest.q, q_dot=np.zeros((2, 2)), q_ddot=np.zeros((2, 2)),
        tau_ff=np.zeros((2, 2)), residual=np.zeros((2, 3)), segment=np.zeros(2, dtype=np.int64))
    start_ns = t - 500_000_000                     # first used 0.5 s in: 0.25 m ahead
    r.jtraj.publish(trajectory_to_joint_trajectory(arrays, start_ns))
    r.straj.publish(trajectory_to_shell_trajectory(arrays, start_ns, R))
    _drive(r, here, t, 5_000_000, 20, modes)
    st = r.status()
    assert 'not executed' not in st.message, st.message
    vals = values_from_status(st)
    assert vals['reference'] == 'trajectory', st.message
    # A plan from rest first used with the robot at rest at its start: executed from its
    # start now, not chased 0.25 m behind its reference (which ended in a safe stop).
    assert vals['late_plans_retimed'] == '1', vals
    assert float(vals['position_error_m']) < 0.01, vals
    assert not any(m.startswith('stopping') for m in modes), modes
    # told on control_mode, so the generator's schedule follows (the plan named by its stamp)
    notices = [re.fullmatch(rf'retimed: plan {start_ns} started (\d+) ns late', m)
               for m in modes]
    late = [int(n[1]) for n in notices if n]
    assert len(late) == 1 and late[0] >= 500_000_000, modes
    # Retimed at the update's own instant (on the 5 ms state grid), not at the reference
    # instant half a period later (controller.hold_midpoint): a start that absorbed the
    # look-ahead left the predicted state half a period ahead of its reference.
    assert late[0] % 5_000_000 == 0, f'retimed {late[0]} ns late: off the update instants'


def test_a_position_jump_drops_the_plan_holds_and_reports_it(rig):
    """A state discontinuity (a rebooted or relocalised plant) never resumes the old plan."""
    r, modes = _mode_rig(rig)
    here = SphereState.at_rest(0.0, 0.0)
    t = _drive(r, here, 1_000_000_000, 5_000_000, 20, modes)
    _plan_at(r, 0.0, 0.0, t, 30.0)
    t = _drive(r, here, t, 5_000_000, 20, modes)
    assert 'tracking' in r.status().message
    there = SphereState.at_rest(0.5, 0.0)          # the state source jumped by 0.5 m
    t = _drive(r, there, t, 5_000_000, 300, modes)
    stops = [m for m in modes if m.startswith('stopping: ')]
    assert len(stops) == 1 and stops[0].startswith('stopping: state discontinuity: position '
                                                   'jumped'), modes
    assert any(m.startswith('stopped: state discontinuity') for m in modes), modes
    assert 'resume' not in modes, 'after a discontinuity the old goal is over'
    st = r.status()
    vals = values_from_status(st)
    assert st.level == DiagnosticStatus.ERROR and 'state discontinuity' in st.message
    assert vals['reference'] == 'brake', 'the plan is dropped'
    assert max(abs(float(c[0])) + abs(float(c[1])) for c in r.cmds[-20:]) < 1e-6, (
        'held at rest where the robot now is, not pulled back to the old plan')
    _plan_at(r, 0.5, 0.0, t, 5.0)
    _drive(r, there, t, 5_000_000, 20, modes)
    assert 'tracking' in r.status().message, 'the next plan releases the hold'
