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

"""The params package is ROS-free and below the adapters, nodes and tools."""

import subprocess
import sys


def test_the_params_package_imports_no_ros_and_no_upper_layer():
    """Tools and tests read the node parameters without rclpy, a node or an adapter."""
    probe = ('import sys, pkgutil, importlib, ros_sphere_robot.params as p\n'
             'for m in pkgutil.iter_modules(p.__path__):\n'
             '    importlib.import_module("ros_sphere_robot.params." + m.name)\n'
             'print(" ".join(sorted(m for m in sys.modules if m.split(".")[0] == "rclpy"\n'
             '    or m.startswith(("ros_sphere_robot.nodes", "ros_sphere_robot.adapters",\n'
             '                     "ros_sphere_robot.tools", "ros_sphere_robot.bag")))))\n')
    res = subprocess.run([sys.executable, '-c', probe], capture_output=True, text=True,
                         timeout=120)
    assert res.returncode == 0, res.stderr
    assert res.stdout.strip() == '', f'params imports {res.stdout.strip()}'
