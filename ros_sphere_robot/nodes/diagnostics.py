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
Node diagnostics: one ``DiagnosticStatus`` per node on ``diagnostics``, at a fixed rate.

* :class:`Status` is a node's health at one instant: a level (``OK``, ``WARN``, ``ERROR``,
  ``STALE``, re-exported here from ``adapters.diagnostics``), a message a user can act on and
  ordered key/value figures. A node builds it in a status callback, from plain values (the
  monitors of ``core.monitoring``, its counters).
* :class:`NodeDiagnostics` publishes it at a fixed rate on the node clock; a steady (wall)
  timer watches that clock, so a node on simulated time whose ``/clock`` stopped (a dead
  plant) still reports: ERROR ``clock stopped (no /clock for N s)`` at the same rate, on wall
  time.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Any, Callable, Mapping

from diagnostic_msgs.msg import DiagnosticArray
from rclpy.clock import Clock, ClockType
from rclpy.node import Node

from ros_sphere_robot.adapters.diagnostics import (array_to_msg, ERROR, OK, STALE,
                                                   status_to_msg, WARN)
from ros_sphere_robot.adapters.qos import DIAGNOSTICS_QOS

__all__ = ['OK', 'WARN', 'ERROR', 'STALE', 'Status', 'NodeDiagnostics']

_NS = 1_000_000_000


@dataclass(frozen=True)
class Status:
    """
    Health of a node at one instant: what :class:`NodeDiagnostics` publishes.

    Attributes
    ----------
    level : int
        ``OK``, ``WARN``, ``ERROR`` or ``STALE``.
    message : str
        One line a user can act on.
    values : mapping
        Ordered key/value pairs (figures, counters).

    """

    level: int
    message: str
    values: Mapping[str, Any]


class NodeDiagnostics:
    """
    Publish one ``DiagnosticStatus`` per node on ``diagnostics`` at a fixed rate.

    The publication timer runs on the node clock (simulated time with ``use_sim_time``), and a
    second timer at the same rate on the steady clock checks that the node clock advances.
    When it has not for ``clock_timeout_s`` of wall time (``/clock`` stopped: the plant that
    publishes it died, or never came), no node-clock timer fires any more (watchdogs
    included), so the steady timer publishes instead: ERROR ``clock stopped (no /clock for
    N s): <the node's last status>``, one log line when it stops and one when it runs again.

    Parameters
    ----------
    node : rclpy.node.Node
        The owning node (its clock stamps the array; its name names the status).
    task : str
        What the status is about (``'plant'``, ``'controller'``); the status name is
        ``'<fully qualified node name>: <task>'``.
    collect : callable
        Returns the current :class:`Status`; called on every publication.
    rate_hz : float
        Publication rate [Hz].
    topic : str
        Relative topic name (default ``'diagnostics'``, so a namespace groups a robot).
    clock_timeout_s : float, optional
        Wall time without the node clock advancing that counts as a stopped clock [s]
        (default: 3 publication periods, at least 2 s).

    """

    def __init__(self, node: Node, task: str, collect: Callable[[], Status],
                 rate_hz: float = 1.0, topic: str = 'diagnostics',
                 clock_timeout_s: float | None = None) -> None:
        self._node = node
        self._collect = collect
        self.name = f'{node.get_fully_qualified_name()}: {task}'
        self._hardware_id = node.get_namespace().strip('/') or 'sphere_robot'
        self.publisher = node.create_publisher(DiagnosticArray, topic, DIAGNOSTICS_QOS)
        self._timer = node.create_timer(1.0 / rate_hz, self.publish)
        self.clock_timeout_s = (max(2.0, 3.0 / rate_hz) if clock_timeout_s is None
                                else float(clock_timeout_s))
        self._steady = Clock(clock_type=ClockType.STEADY_TIME)
        self._clock_ns = node.get_clock().now().nanoseconds
        self._advanced_wall_ns = self._steady.now().nanoseconds
        self.clock_stopped = False
        self._watch = node.create_timer(1.0 / rate_hz, self._on_steady, clock=self._steady)

    def _on_steady(self) -> None:
        """Check that the node clock advances; publish on wall time while it does not."""
        now_ns = self._node.get_clock().now().nanoseconds
        wall_ns = self._steady.now().nanoseconds
        if now_ns != self._clock_ns:
            self._clock_ns, self._advanced_wall_ns = now_ns, wall_ns
            if self.clock_stopped:
                self.clock_stopped = False
                self._node.get_logger().info('clock running again')
            return
        stopped_s = (wall_ns - self._advanced_wall_ns) / _NS
        if stopped_s < self.clock_timeout_s:
            return
        if not self.clock_stopped:
            self.clock_stopped = True
            self._node.get_logger().error(
                f'clock stopped: no /clock for {stopped_s:.1f} s (is the plant alive?); '
                'reporting on wall time')
        status = self._collect()
        self.publish(Status(ERROR, f'clock stopped (no /clock for {stopped_s:.1f} s): '
                                   f'{status.message}', status.values))

    def publish(self, status: Status | None = None) -> DiagnosticArray:
        """Collect (unless given) and publish the status now; return the message."""
        if status is None:
            status = self._collect()
        msg = array_to_msg(self._node.get_clock().now().to_msg(),
                           [status_to_msg(self.name, status.level, status.message,
                                          status.values, self._hardware_id)])
        self.publisher.publish(msg)
        return msg

    def destroy(self) -> None:
        """Destroy the timers and publisher (the node's ``destroy_node`` also does)."""
        self._node.destroy_timer(self._timer)
        self._node.destroy_timer(self._watch)
        self._node.destroy_publisher(self.publisher)
