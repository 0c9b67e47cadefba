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
The parameter dataclasses of the stack's nodes, ROS-free: one module per node.

Each module holds the dataclasses of one node's own parameters (``params.path_input``,
``params.trajectory_generator``, ``params.fat_controller``, ``params.plant_sim``,
``params.mcap_recorder``), declared with :func:`ros_sphere_robot.core.parameters.param` and
validated by :func:`~ros_sphere_robot.core.parameters.check_fields`: their defaults, units,
ranges and descriptions. The nodes declare them as ROS parameters
(``nodes.parameters.DataclassParameters``); the tools (``offline_run``) and the tests read
them without importing a node or rclpy. Only ``core`` is imported here.
"""
