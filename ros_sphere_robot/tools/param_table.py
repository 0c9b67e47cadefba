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
Print the parameter tables of the stack's nodes, read from the nodes themselves.

Each node is created in-process (an isolated rclpy context, no executor) and every parameter it
declares is listed with its type, default, unit and range, read-only flag and description, as
``ros2 param describe`` would show them. The README's parameter section is this output; a test
keeps the two equal (``python -m ros_sphere_robot.tools.param_table``).
"""

from __future__ import annotations

import argparse
import importlib
import math
import sys
from typing import Any

from rcl_interfaces.msg import ParameterDescriptor, ParameterType
from rclpy.exceptions import ParameterUninitializedException

NODES = (
    ('path_input', 'ros_sphere_robot.nodes.path_input_node', 'PathInputNode'),
    ('trajectory_generator', 'ros_sphere_robot.nodes.trajectory_generator_node',
     'TrajectoryGeneratorNode'),
    ('fat_controller', 'ros_sphere_robot.nodes.fat_controller_node', 'FatControllerNode'),
    ('plant_sim', 'ros_sphere_robot.nodes.plant_sim_node', 'PlantSimNode'),
)

BEGIN = '<!-- BEGIN PARAMETER TABLES (python -m ros_sphere_robot.tools.param_table) -->'
END = '<!-- END PARAMETER TABLES -->'

_TYPES = {ParameterType.PARAMETER_BOOL: 'bool', ParameterType.PARAMETER_INTEGER: 'int',
          ParameterType.PARAMETER_DOUBLE: 'double', ParameterType.PARAMETER_STRING: 'string',
          ParameterType.PARAMETER_BYTE_ARRAY: 'byte[]',
          ParameterType.PARAMETER_BOOL_ARRAY: 'bool[]',
          ParameterType.PARAMETER_INTEGER_ARRAY: 'int[]',
          ParameterType.PARAMETER_DOUBLE_ARRAY: 'double[]',
          ParameterType.PARAMETER_STRING_ARRAY: 'string[]'}


def _shortest(value: float) -> str:
    """Return ``value`` as %g with 6 or more digits, as many as read back as ``value``."""
    for digits in range(6, 17):   # 200, 1e+07, 6.283185307179586 (not 6.28319 > 2 pi)
        text = f'{value:.{digits}g}'
        if float(text) == value:
            return text
    return f'{value:.17g}'


def _fmt(value: Any) -> str:
    if isinstance(value, float):
        return _shortest(value)
    if isinstance(value, (list, tuple)) or hasattr(value, 'tolist'):
        return '[' + ', '.join(_fmt(v) for v in list(value)) + ']'
    if isinstance(value, bool):
        return str(value).lower()
    return str(value)


def _range(desc: ParameterDescriptor) -> str:
    if desc.floating_point_range:
        r = desc.floating_point_range[0]
        lo = '' if r.from_value <= -1e300 else _fmt(r.from_value)
        hi = '' if r.to_value >= 1e300 else _fmt(r.to_value)
        return f'[{lo}, {hi}]'
    if desc.integer_range:
        r = desc.integer_range[0]
        lo = '' if r.from_value <= -2 ** 62 else str(r.from_value)
        hi = '' if r.to_value >= 2 ** 62 else str(r.to_value)
        return f'[{lo}, {hi}]'
    return ''


def node_rows(node: Any) -> list[str]:
    """Return one Markdown table row per parameter the node declares (sorted by name)."""
    rows = []
    for name in sorted(node._parameters):  # noqa: SLF001 - the node's declared parameters
        desc = node.describe_parameter(name)
        try:
            value = node.get_parameter(name).value
        except ParameterUninitializedException:   # declared with a type, no default
            value = '(no default)'
        text = ' '.join(desc.description.split()) or '(ROS built-in)'
        if isinstance(value, float) and not math.isfinite(value):
            value = str(value)
        rows.append(f'| `{name}` | {_TYPES.get(desc.type, "?")} | {_fmt(value)} | '
                    f'{_range(desc)} | {"yes" if desc.read_only else ""} | '
                    f'{text.replace("|", chr(92) + "|")} |')
    return rows


def tables() -> str:
    """Create every node of :data:`NODES` and return their parameter tables as Markdown."""
    import rclpy
    from rclpy.context import Context

    out = [BEGIN]
    context = Context()
    rclpy.init(args=[], context=context)
    try:
        for exe, module, cls_name in NODES:
            cls = getattr(importlib.import_module(module), cls_name)
            node = cls(context=context)
            try:
                out += ['', f'#### `{exe}`', '',
                        '| name | type | default | range | read-only | description |',
                        '|---|---|---|---|---|---|'] + node_rows(node)
            finally:
                node.destroy_node()
    finally:
        rclpy.try_shutdown(context=context)
    out += ['', END]
    return '\n'.join(out) + '\n'


def main(argv: list[str] | None = None) -> int:
    """Print the tables (``--help`` for usage)."""
    parser = argparse.ArgumentParser(
        prog='python -m ros_sphere_robot.tools.param_table',
        description='Print the parameter tables of the stack nodes (defaults without YAML).')
    parser.parse_args(argv)
    sys.stdout.write(tables())
    return 0


if __name__ == '__main__':
    raise SystemExit(main())
