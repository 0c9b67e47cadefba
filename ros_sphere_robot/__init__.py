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
ros_sphere_robot: planning, control and simulation for a pendulum-driven spherical robot.

Subpackages
-----------
core
    The ROS-free science: dynamics, planning, control, simulation.
bag
    ROS-free rosbag2-compatible MCAP bags: writing, reading, recovery, playback schedule.
adapters
    Pure conversions between ROS messages and core value objects.
nodes
    Thin rclpy nodes, one module per executable.
tools
    Command-line tools (main job runner, offline runs, reports, tables).
"""

__version__ = '0.1.0'
