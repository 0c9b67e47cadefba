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
NodeDiagnostics on simulated time: a stopped /clock (a dead plant) is still reported.

Every node-clock timer stops with /clock; the diagnostics' steady timer keeps publishing an
ERROR 'clock stopped (no /clock for N s)' on wall time, and the node-clock reports resume
with the clock.
"""

import os
import time

from builtin_interfaces.msg import Time
from diagnostic_msgs.msg import DiagnosticArray, DiagnosticStatus
import pytest
from rclpy.executors import SingleThreadedExecutor
from rclpy.node import Node
from rclpy.parameter import Parameter

from ros_sphere_robot.nodes.common import DIAGNOSTICS_QOS, NodeDiagnostics, OK, Status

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
