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

"""The core must never import rclpy or a message package (STYLE.md: a ROS-free core)."""

import ast
from pathlib import Path

CORE = Path(__file__).resolve().parents[1] / 'ros_sphere_robot' / 'core'
FORBIDDEN_PREFIXES = ('rclpy', 'rosidl', 'rcl_interfaces', 'builtin_interfaces', 'launch',
                      'ament_index_python', 'rosgraph_msgs')


def _imported_modules(path):
    tree = ast.parse(path.read_text(), filename=str(path))
    for node in ast.walk(tree):
        if isinstance(node, ast.Import):
            for alias in node.names:
                yield alias.name
        elif isinstance(node, ast.ImportFrom) and node.module and node.level == 0:
            yield node.module


def _is_ros(module):
    top = module.split('.')[0]
    return top.startswith(FORBIDDEN_PREFIXES) or top.endswith('_msgs') or top.endswith('_srvs')


def test_core_has_modules():
    assert any(CORE.glob('*.py')), 'the core package is missing'


def test_core_imports_no_ros():
    offenders = [f'{p.relative_to(CORE)}: import {m}' for p in sorted(CORE.rglob('*.py'))
                 for m in _imported_modules(p) if _is_ros(m)]
    assert not offenders, 'ROS imports in the ROS-free core:\n' + '\n'.join(offenders)


def test_checker_detects_ros_imports(tmp_path):
    bad = tmp_path / 'bad.py'
    bad.write_text('import rclpy\nfrom nav_msgs.msg import Path\nimport numpy\n')
    found = [m for m in _imported_modules(bad) if _is_ros(m)]
    assert found == ['rclpy', 'nav_msgs.msg'], 'the checker must flag rclpy and *_msgs imports'
