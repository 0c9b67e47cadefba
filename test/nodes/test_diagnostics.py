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
What the nodes' diagnostics report: a stopped /clock, a parameter running on a fallback.

On simulated time every node-clock timer stops with /clock; the diagnostics' steady timer
keeps publishing an ERROR 'clock stopped (no /clock for N s)' on wall time, and the node-clock
reports resume with the clock.

A value refused at start leaves the node on a fallback (the default) that is not what was
asked for (issue 14): its diagnostic stays ERROR, naming the parameter, on every publication
until a valid value is set.
"""

import os
import time

from builtin_interfaces.msg import Time
from diagnostic_msgs.msg import DiagnosticArray, DiagnosticStatus
import pytest
from rclpy.executors import SingleThreadedExecutor
from rclpy.node import Node
from rclpy.parameter import Parameter
from rclpy.parameter_client import AsyncParameterClient

from ros_sphere_robot.adapters.diagnostics import values_from_status
from ros_sphere_robot.adapters.qos import DIAGNOSTICS_QOS
from ros_sphere_robot.core.model import SphereParams
from ros_sphere_robot.nodes.diagnostics import NodeDiagnostics, OK, Status
from ros_sphere_robot.nodes.plant_sim_node import PlantSimNode

from rosgraph_msgs.msg import Clock

pytestmark = pytest.mark.ros


def test_a_stopped_sim_clock_is_reported_on_wall_time(ros_context):
    clock_topic = f'/diag_test_clock_{os.getpid()}'
    node = Node('sim_node', context=ros_context, namespace='/diag_test',
                cli_args=['--ros-args', '-r', f'/clock:={clock_topic}'],
                parameter_overrides=[Parameter('use_sim_time', value=True)])
    probe = Node('diag_probe', context=ros_context, namespace='/diag_test')
    got = []
    probe.create_subscription(DiagnosticArray, 'diagnostics', got.append, DIAGNOSTICS_QOS)
    clock_pub = probe.create_publisher(Clock, clock_topic, 10)
    NodeDiagnostics(node, 'test', lambda: Status(OK, 'fine', {'x': 1}), rate_hz=10.0)
    executor = SingleThreadedExecutor(context=ros_context)
    executor.add_node(node)
    executor.add_node(probe)

    def run(seconds, tick_clock):
        t_ns = run.t_ns
        end = time.monotonic() + seconds
        while time.monotonic() < end:
            if tick_clock:
                t_ns += 10_000_000
                clock_pub.publish(Clock(clock=Time(sec=t_ns // 10**9,
                                                   nanosec=t_ns % 10**9)))
            executor.spin_once(timeout_sec=0.01)
        run.t_ns = t_ns
    run.t_ns = 1_000_000_000

    def statuses():
        return [m.status[0] for m in got]
    try:
        run(2.0, tick_clock=True)
        assert statuses() and all(s.level == DiagnosticStatus.OK for s in statuses()), (
            'a running simulated clock: the node-clock timer reports')
        got.clear()
        end = time.monotonic() + 30.0           # generous: wait for the condition
        while time.monotonic() < end and sum(
                s.level == DiagnosticStatus.ERROR for s in statuses()) < 3:
            run(0.1, tick_clock=False)
        stopped = [s for s in statuses() if s.level == DiagnosticStatus.ERROR]
        assert len(stopped) >= 3, (
            f'{len(got)} diagnostics after /clock stopped: the node must keep reporting on '
            'wall time')
        assert stopped[-1].message.startswith('clock stopped (no /clock for ')
        assert stopped[-1].message.endswith(': fine'), 'the last status follows'
        got.clear()
        end = time.monotonic() + 30.0
        while time.monotonic() < end and not any(
                s.level == DiagnosticStatus.OK for s in statuses()):
            run(0.1, tick_clock=True)
        assert statuses()[-1].level == DiagnosticStatus.OK, 'the clock runs again: OK'
    finally:
        executor.shutdown()
        probe.destroy_node()
        node.destroy_node()


def test_a_parameter_on_a_fallback_is_an_error_on_every_diagnostic(ros_context):
    """
    Issue 14 item 4, on a real plant_sim node and its published diagnostics.

    robot.pendulum_com = 0.2 m puts the pendulum outside the 0.1 m shell (SphereParams
    rejects it: the plant simulates the default robot), command_timeout_s = -1 s is out of
    range (the default 0.1 s is used). Neither model nor watchdog is the one asked for, so
    every diagnostic is ERROR and names both, until ``ros2 param set`` gives valid values.
    """
    ns = '/fallback_test'
    plant = PlantSimNode(context=ros_context, namespace=ns, parameter_overrides=[
        Parameter('publish_rate_hz', value=50.0),       # light on the shared cores
        Parameter('markers_rate_hz', value=0.0),
        Parameter('diagnostics_rate_hz', value=10.0),
        Parameter('robot.pendulum_com', value=0.2),     # cross-field: above the shell radius
        Parameter('command_timeout_s', value=-1.0)])    # out of range
    probe = Node('fallback_probe', context=ros_context, namespace=ns)
    got = []
    probe.create_subscription(DiagnosticArray, 'diagnostics', lambda m: got.append(m.status[0]),
                              DIAGNOSTICS_QOS)
    client = AsyncParameterClient(probe, plant.get_fully_qualified_name())
    executor = SingleThreadedExecutor(context=ros_context)
    executor.add_node(plant)
    executor.add_node(probe)

    def spin_until(condition, timeout=30.0):        # generous: the cores are shared
        end = time.monotonic() + timeout
        while time.monotonic() < end and not condition():
            executor.spin_once(timeout_sec=0.01)
        return condition()

    def publications(n):
        """Return the next ``n`` diagnostics published (skip one: it may predate a set)."""
        got.clear()
        assert spin_until(lambda: len(got) >= n + 1), f'{len(got)} diagnostics received'
        return got[1:n + 1]

    def ros2_param_set(name, value):
        assert spin_until(client.services_are_ready), 'the parameter services of plant_sim'
        future = client.set_parameters([Parameter(name, value=value)])
        assert spin_until(future.done), f'no answer to setting {name}'
        result = future.result().results[0]
        assert result.successful, result.reason

    try:
        assert plant._robot.value == SphereParams(), 'the plant runs on the default robot'
        for st in publications(5):
            assert st.level == DiagnosticStatus.ERROR, (
                f'a parameter on a fallback is not OK: {st.message}')
            assert ('parameter robot.pendulum_com on fallback 0.04 (given 0.2 refused: '
                    'SphereParams.pendulum_com = 0.2 m must be below shell_radius = 0.1 m)'
                    in st.message), st.message
            assert ('parameter command_timeout_s on fallback 0.1 (given -1.0 refused: '
                    in st.message), st.message
            assert st.message.endswith('; simulating; no effort_cmd received yet (zero torque)')
            assert values_from_status(st)['parameters_on_fallback'] == (
                'command_timeout_s, robot.pendulum_com')

        ros2_param_set('robot.pendulum_com', 0.05)
        assert plant._robot.value.pendulum_com == 0.05
        for st in publications(3):
            assert st.level == DiagnosticStatus.ERROR, 'command_timeout_s is still a fallback'
            assert 'robot.pendulum_com on fallback' not in st.message, st.message
            assert 'parameter command_timeout_s on fallback' in st.message, st.message
            assert values_from_status(st)['parameters_on_fallback'] == 'command_timeout_s'

        ros2_param_set('command_timeout_s', 0.5)
        for st in publications(3):
            assert st.level == DiagnosticStatus.OK, st.message
            assert st.message == 'simulating; no effort_cmd received yet (zero torque)'
            assert values_from_status(st)['parameters_on_fallback'] == ''
    finally:
        executor.shutdown()
        probe.destroy_node()
        plant.destroy_node()
