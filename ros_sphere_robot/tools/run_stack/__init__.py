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
run_stack: the main job - start the whole stack, roll it to a goal, summarise, stop cleanly.

A package of four modules, re-exported here (``from ros_sphere_robot.tools.run_stack import
Monitor, Stack``; the console script is ``ros_sphere_robot.tools.run_stack:main``,
``python -m ros_sphere_robot.tools.run_stack`` runs it too):

* :mod:`~ros_sphere_robot.tools.run_stack.supervisor`: :class:`Stack`, the stack's processes
  (the real executables, their logs, simulated time and lockstep, a clean stop), the
  :class:`WatchedProcess` helper, the executables and paths;
* :mod:`~ros_sphere_robot.tools.run_stack.dds`: the nodes' DDS environment (Fast DDS over UDP
  only, whatever the discovery range);
* :mod:`~ros_sphere_robot.tools.run_stack.monitor`: :class:`Monitor`, an rclpy node that sends
  goals and measures the run (odom, torques, diagnostics, ``at_goal``, :class:`RunSummary`);
* :mod:`~ros_sphere_robot.tools.run_stack.cli`: the ``run_stack`` command (:func:`main`).

:class:`Stack` and :class:`Monitor` are reused by the integration tests and the benchmarks.
"""

from ros_sphere_robot.tools.run_stack.cli import DEFAULT_PATH, main, run
from ros_sphere_robot.tools.run_stack.dds import dds_overrides, localhost_udp_profile
from ros_sphere_robot.tools.run_stack.monitor import Monitor, PLANT_FAILURE_PREFIX, RunSummary
from ros_sphere_robot.tools.run_stack.supervisor import (config_path, executable_path,
                                                         PACKAGE, RECORDER, Stack,
                                                         stack_environment, STACK_EXECUTABLES,
                                                         WatchedProcess)

__all__ = ['DEFAULT_PATH', 'PACKAGE', 'PLANT_FAILURE_PREFIX', 'RECORDER',
           'STACK_EXECUTABLES', 'Monitor', 'RunSummary', 'Stack', 'WatchedProcess',
           'config_path', 'dds_overrides', 'executable_path', 'localhost_udp_profile',
           'main', 'run', 'stack_environment']
