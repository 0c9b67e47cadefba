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
tools.param_table: the Markdown parameter tables generated from the nodes' own declarations.

The stack's tables are generated once per module; each node is then created again and every
parameter it declares (read through rclpy's public API) must be in its table exactly once, in
name order, with its type, default, range, read-only flag and description rendered faithfully.
``node_rows`` is checked on plain rclpy nodes for the edge values (non-finite and tiny or huge
floats, ints, booleans, empty strings, arrays, one-sided and open ranges, descriptions with
pipes and line breaks, run-time values), ``tables`` on a stand-in node list for its exact
layout, its isolation from the process's ROS context and arguments and its clean-up on errors,
and ``main`` for its command line. That the README holds this output is ``test_readme.py``'s.
"""

import array
import importlib
from importlib.metadata import entry_points
import math
import re
import sys
import types

import pytest
from rcl_interfaces.msg import FloatingPointRange, IntegerRange, ParameterDescriptor
import rclpy
import rclpy.context
from rclpy.node import Node
from rclpy.parameter import Parameter

from ros_sphere_robot.tools import param_table
from ros_sphere_robot.tools.param_table import BEGIN, END, node_rows, NODES, tables

HEADER = '| name | type | default | range | read-only | description |'
SEPARATOR = '|---|---|---|---|---|---|'
FLOAT_MAX = sys.float_info.max      # the nodes' "no bound" for doubles (nodes/parameters.py)
INT_MIN, INT_MAX = -2 ** 63, 2 ** 63 - 1


def _cells(row):
    """Split a Markdown row at its unescaped pipes into its stripped cells."""
    assert row.startswith('| ') and row.endswith(' |'), row
    return [c.strip() for c in re.split(r'(?<!\\)\|', row[1:-1])]


def _sections(text):
    """Map each ``#### `exe``` heading of the tables to the lines of its table."""
    out, current = {}, None
    for line in text.splitlines():
        heading = re.fullmatch(r'#### `(.+)`', line)
        if heading:
            current = out.setdefault(heading.group(1), [])
        elif current is not None and line.startswith('|'):
            current.append(line)
    return out


@pytest.fixture(scope='module')
def generated():
    before = rclpy.ok()
    text = tables()
    assert rclpy.ok() == before, 'tables() must not touch the default context'
    return text


# ---------------------------------------------------------------- the stack's four tables

def test_nodes_are_the_stacks_executables():
    scripts = {e.name: e.value for e in entry_points(group='console_scripts')}
    assert [exe for exe, _, _ in NODES] == ['path_input', 'trajectory_generator',
                                            'fat_controller', 'plant_sim']
    for exe, module, cls_name in NODES:
        assert scripts.get(exe) == f'{module}:main', f'{exe} is not the executable of {module}'
        cls = getattr(importlib.import_module(module), cls_name)
        assert issubclass(cls, Node)


def test_layout_of_the_generated_tables(generated):
    lines = generated.split('\n')
    assert lines[0] == BEGIN and lines[-2:] == [END, ''], 'markers first and last, newline end'
    assert BEGIN.startswith('<!--') and END.startswith('<!--'), 'invisible in rendered Markdown'
    headings = [i for i, line in enumerate(lines) if line.startswith('####')]
    assert [lines[i] for i in headings] == [f'#### `{exe}`' for exe, _, _ in NODES]
    for k, i in enumerate(headings):
        end = headings[k + 1] if k + 1 < len(headings) else len(lines) - 2
        block = lines[i - 1:end]
        assert block[0] == '' and block[2] == '' and block[-1] == '', 'blank-line separated'
        assert block[3:5] == [HEADER, SEPARATOR]
        rows = block[5:-1]
        assert rows and all(len(_cells(row)) == 6 for row in rows), lines[i]


def _type_of(value, cell):
    if isinstance(value, bool):
        return 'bool'
    if isinstance(value, int):
        return 'int'
    if isinstance(value, float):
        return 'double'
    if isinstance(value, str):
        return 'string'
    items = list(value)
    if items and all(isinstance(v, str) for v in items):
        return 'string[]'
    if items and all(isinstance(v, float) for v in items):
        return 'double[]'
    return cell   # an empty array: its element type cannot be told from the value


def _assert_rendered(cell, value):
    """Assert that a default cell shows ``value`` (floats to 6 significant digits)."""
    if isinstance(value, bool):
        assert cell == ('true' if value else 'false')
    elif isinstance(value, int):
        assert cell == str(value)
    elif isinstance(value, float):
        if math.isnan(value):
            assert cell == 'nan'
        else:
            assert float(cell) == pytest.approx(value, rel=5.1e-6, abs=0.0), (cell, value)
    elif isinstance(value, str):
        assert cell == value
    else:
        assert cell.startswith('[') and cell.endswith(']'), cell
        items = [] if cell == '[]' else cell[1:-1].split(', ')
        assert len(items) == len(value), (cell, value)
        for item, v in zip(items, value):
            _assert_rendered(item, v)


def _assert_range(cell, desc):
    if desc.floating_point_range:
        r = desc.floating_point_range[0]
        lo, hi = re.fullmatch(r'\[(.*), (.*)\]', cell).groups()
        for shown, bound in ((lo, r.from_value), (hi, r.to_value)):
            if shown == '':
                assert abs(bound) >= 1e300, f'the finite bound {bound} is not shown'
            else:
                assert float(shown) == pytest.approx(bound, rel=5.1e-6, abs=0.0)
    elif desc.integer_range:
        r = desc.integer_range[0]
        lo, hi = re.fullmatch(r'\[(.*), (.*)\]', cell).groups()
        assert lo == ('' if r.from_value <= -2 ** 62 else str(r.from_value))
        assert hi == ('' if r.to_value >= 2 ** 62 else str(r.to_value))
    else:
        assert cell == ''


@pytest.mark.parametrize('exe, module, cls_name', NODES, ids=[n[0] for n in NODES])
def test_every_declared_parameter_is_in_its_nodes_table(generated, ros_context, exe, module,
                                                        cls_name):
    rows = [_cells(row) for row in _sections(generated)[exe][2:]]
    names = [cells[0].strip('`') for cells in rows]
    node = getattr(importlib.import_module(module), cls_name)(context=ros_context)
    try:
        assert node.get_name() == exe, 'the heading names the node as `ros2 param` does'
        declared = node.get_parameters_by_prefix('')
        assert names == sorted(declared), 'each once, in name order'
        for cells, name in zip(rows, sorted(declared)):
            _, type_cell, default, range_cell, read_only, text = cells
            value = node.get_parameter(name).value
            desc = node.describe_parameter(name)
            assert type_cell == _type_of(value, type_cell) != '?', name
            _assert_rendered(default, value)
            _assert_range(range_cell, desc)
            assert read_only == ('yes' if desc.read_only else ''), name
            expected = ' '.join(desc.description.split()) or '(ROS built-in)'
            assert text.replace('\\|', '|') == expected, name
    finally:
        node.destroy_node()


# ---------------------------------------------------------------- node_rows on plain nodes

def _row(context, name, value, descriptor=None):
    """Return the cells of ``name``'s row of a node that declares just that parameter."""
    node = Node('param_table_test', context=context)
    try:
        node.declare_parameter(name, value, descriptor or ParameterDescriptor())
        rows = {cells[0]: cells for cells in map(_cells, node_rows(node))}
        return rows[f'`{name}`']
    finally:
        node.destroy_node()


@pytest.mark.parametrize('value, type_cell, shown', [
    (2.0, 'double', '2'),                  # no trailing .0
    (0.1, 'double', '0.1'),
    (-0.5, 'double', '-0.5'),
    (0.0008, 'double', '0.0008'),
    (1e-9, 'double', '1e-09'),             # tiny and huge doubles in exponent form
    (1e7, 'double', '1e+07'),
    (math.pi, 'double', '3.141592653589793'),   # every digit it takes to read back as pi
    (math.nan, 'double', 'nan'),
    (math.inf, 'double', 'inf'),
    (-math.inf, 'double', '-inf'),
    (200000, 'int', '200000'),             # integers in full, never in exponent form
    (-3, 'int', '-3'),
    (2 ** 40, 'int', '1099511627776'),
    (True, 'bool', 'true'),                # YAML spelling, not Python's
    (False, 'bool', 'false'),
    ('odom', 'string', 'odom'),
    ('', 'string', ''),
    ([25.0, 40.0, 55.0], 'double[]', '[25, 40, 55]'),
    ([0.5, math.nan, -math.inf], 'double[]', '[0.5, nan, -inf]'),
    (['rk4', 'two words'], 'string[]', '[rk4, two words]'),
    ([1, 2, 3], 'int[]', '[1, 2, 3]'),
    ([True, False], 'bool[]', '[true, false]'),
], ids=repr)
def test_types_and_defaults_are_rendered(ros_context, value, type_cell, shown):
    name, typ, default, range_cell, read_only, text = _row(ros_context, 'p', value)
    assert (name, typ, default, range_cell, read_only) == ('`p`', type_cell, shown, '', '')
    assert text == '(ROS built-in)', 'no description given'


def test_a_parameter_declared_with_a_type_and_no_value_has_no_default(ros_context):
    node = Node('param_table_test', context=ros_context)
    try:
        node.declare_parameter('x', Parameter.Type.DOUBLE)
        rows = {cells[0]: cells for cells in map(_cells, node_rows(node))}
    finally:
        node.destroy_node()
    assert rows['`x`'][1:3] == ['double', '(no default)']


def _float_range(lo, hi):
    return ParameterDescriptor(floating_point_range=[
        FloatingPointRange(from_value=lo, to_value=hi, step=0.0)])


def _int_range(lo, hi):
    return ParameterDescriptor(integer_range=[IntegerRange(from_value=lo, to_value=hi, step=1)])


@pytest.mark.parametrize('value, descriptor, shown', [
    (0.5, _float_range(0.0, 1.0), '[0, 1]'),
    (1.0, _float_range(0.001, 1e7), '[0.001, 1e+07]'),
    (0.0, _float_range(-2.0 * math.pi, 2.0 * math.pi), '[-6.283185307179586, 6.283185307179586]'),
    (1.0, _float_range(0.0, FLOAT_MAX), '[0, ]'),           # open ends are left blank
    (1.0, _float_range(-FLOAT_MAX, 5.0), '[, 5]'),
    (1.0, _float_range(-FLOAT_MAX, FLOAT_MAX), '[, ]'),
    (1.0, _float_range(-math.inf, math.inf), '[, ]'),
    (1.0, _float_range(-1e12, 1e12), '[-1e+12, 1e+12]'),    # large, but a bound
    (5, _int_range(2, 1000000), '[2, 1000000]'),
    (5, _int_range(0, 2147483647), '[0, 2147483647]'),
    (5, _int_range(1, INT_MAX), '[1, ]'),
    (5, _int_range(INT_MIN, 5), '[, 5]'),
    (5, _int_range(-7, 7), '[-7, 7]'),
], ids=lambda v: v if isinstance(v, str) else '')
def test_ranges_are_rendered(ros_context, value, descriptor, shown):
    assert _row(ros_context, 'p', value, descriptor)[3] == shown


def test_read_only_flag(ros_context):
    assert _row(ros_context, 'p', 1.0, ParameterDescriptor(read_only=True))[4] == 'yes'
    assert _row(ros_context, 'p', 1.0, ParameterDescriptor(read_only=False))[4] == ''


@pytest.mark.parametrize('description, shown', [
    ('Rate of the loop. [Hz]', 'Rate of the loop. [Hz]'),
    ('One line\n   wrapped  over\ttwo.', 'One line wrapped over two.'),   # one table row
    ('Maximum |theta| of a swing.', r'Maximum \|theta\| of a swing.'),  # not a cell break
    ('  ', '(ROS built-in)'),
    ('', '(ROS built-in)'),
])
def test_descriptions_fit_in_one_cell(ros_context, description, shown):
    cells = _row(ros_context, 'p', 1.0, ParameterDescriptor(description=description))
    assert len(cells) == 6 and cells[5] == shown


def test_rows_of_a_plain_node_are_sorted_and_include_rclpys_own(ros_context):
    node = Node('param_table_test', context=ros_context)
    try:
        for name in ('zeta', 'alpha.beta', 'alpha', 'Mixed'):
            node.declare_parameter(name, 1)
        rows = node_rows(node)
    finally:
        node.destroy_node()
    names = [_cells(row)[0].strip('`') for row in rows]
    assert names == sorted(['zeta', 'alpha.beta', 'alpha', 'Mixed', 'use_sim_time',
                            'start_type_description_service'])
    assert rows[names.index('use_sim_time')] == \
        '| `use_sim_time` | bool | false |  |  | (ROS built-in) |'
    assert _cells(rows[names.index('start_type_description_service')])[1:5] == \
        ['bool', 'true', '', 'yes']


def test_rows_show_the_current_value(ros_context):
    # tables() creates the nodes without overrides, so "current" is the declared default; a
    # value set since (or given at start) is what ros2 param get would answer too.
    node = Node('param_table_test', context=ros_context,
                parameter_overrides=[Parameter('given', value=0.25)])
    try:
        node.declare_parameter('given', 1.0)
        node.declare_parameter('set_later', [1.0, 2.0])
        node.declare_parameter('flag', False)
        node.set_parameters([Parameter('set_later', value=array.array('d', [3.0, 4.5])),
                             Parameter('flag', value=True)])
        rows = {c[0]: c for c in map(_cells, node_rows(node))}
    finally:
        node.destroy_node()
    assert rows['`given`'][2] == '0.25'
    assert rows['`set_later`'][1:3] == ['double[]', '[3, 4.5]']
    assert rows['`flag`'][2] == 'true'


# ---------------------------------------------------------------- tables() on stand-in nodes

DESTROYED = []


class _StandInNode(Node):

    def __init__(self, context=None):
        super().__init__('stand_in', context=context)
        self.declare_parameter('frame_id', 'odom', ParameterDescriptor(
            description='Floor frame.'))
        self.declare_parameter('rate_hz', 200.0, ParameterDescriptor(
            description='Control rate. [Hz]', read_only=True,
            floating_point_range=[FloatingPointRange(from_value=1.0, to_value=2000.0)]))

    def destroy_node(self):
        DESTROYED.append(self.get_name())
        return super().destroy_node()


class _BrokenNode:

    def __init__(self, context=None):
        raise RuntimeError('cannot start')


@pytest.fixture
def stand_ins(monkeypatch):
    """Point NODES at a stand-in module; record the contexts tables() creates."""
    module = types.ModuleType('param_table_stand_ins')
    module.StandInNode, module.BrokenNode = _StandInNode, _BrokenNode
    monkeypatch.setitem(sys.modules, module.__name__, module)
    contexts = []

    class RecordingContext(rclpy.context.Context):

        def __init__(self):
            super().__init__()
            contexts.append(self)

    monkeypatch.setattr(rclpy.context, 'Context', RecordingContext)
    DESTROYED.clear()
    return module.__name__, contexts


def test_tables_layout_for_one_node(stand_ins, monkeypatch):
    module, contexts = stand_ins
    monkeypatch.setattr(param_table, 'NODES', (('first_exe', module, 'StandInNode'),))
    # ROS arguments of the calling process must not leak into the "defaults"
    monkeypatch.setattr(sys, 'argv', ['x', '--ros-args', '-p', 'frame_id:=elsewhere',
                                      '-p', 'rate_hz:=5.0'])
    default_context_ok = rclpy.ok()
    lines = tables().split('\n')
    assert lines[:6] == [BEGIN, '', '#### `first_exe`', '', HEADER, SEPARATOR]
    assert lines[6:8] == ['| `frame_id` | string | odom |  |  | Floor frame. |',
                          '| `rate_hz` | double | 200 | [1, 2000] | yes | Control rate. [Hz] |']
    assert [_cells(row)[0] for row in lines[8:10]] == ['`start_type_description_service`',
                                                       '`use_sim_time`']
    assert lines[10:] == ['', END, '']
    assert len(contexts) == 1 and not contexts[0].ok(), 'its own context, shut down after'
    assert DESTROYED == ['stand_in'] and rclpy.ok() == default_context_ok


def test_tables_lists_the_nodes_in_order_and_repeats_the_built_ins(stand_ins, monkeypatch):
    module, _ = stand_ins
    monkeypatch.setattr(param_table, 'NODES', (('b_second', module, 'StandInNode'),
                                               ('a_first', module, 'StandInNode')))
    text = tables()
    assert list(_sections(text)) == ['b_second', 'a_first'], 'NODES order, not sorted'
    for rows in _sections(text).values():
        assert len(rows) == 2 + 4
    assert DESTROYED == ['stand_in', 'stand_in']


def test_tables_cleans_up_when_a_node_fails(stand_ins, monkeypatch):
    module, contexts = stand_ins
    monkeypatch.setattr(param_table, 'NODES', (('ok', module, 'StandInNode'),
                                               ('broken', module, 'BrokenNode')))
    with pytest.raises(RuntimeError, match='cannot start'):
        tables()
    assert DESTROYED == ['stand_in'], 'the node already made is destroyed'
    assert len(contexts) == 1 and not contexts[0].ok(), 'and the context shut down'


# ---------------------------------------------------------------- command line

def test_main_prints_the_tables(monkeypatch, capsys):
    monkeypatch.setattr(param_table, 'tables', lambda: '<!-- stand-in -->\n')
    assert param_table.main([]) == 0
    assert capsys.readouterr().out == '<!-- stand-in -->\n'


def test_main_usage_and_bad_arguments(capsys):
    with pytest.raises(SystemExit) as exc:
        param_table.main(['--help'])
    assert exc.value.code == 0
    assert 'python -m ros_sphere_robot.tools.param_table' in capsys.readouterr().out
    with pytest.raises(SystemExit) as exc:
        param_table.main(['--yaml', 'config/plant_sim.yaml'])
    assert exc.value.code == 2
    assert 'unrecognized arguments' in capsys.readouterr().err
