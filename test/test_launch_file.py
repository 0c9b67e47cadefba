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
launch/stack.launch.py: structure checked without ``launch`` (not installable here).

``launch`` and ``launch_ros`` are replaced by recording stand-ins (a few lines each, no
behaviour), so the file's own logic runs: the declared arguments, and for given argument
values the nodes it would start, with their executables, namespace and parameters.
"""

import importlib.util
import os
from pathlib import Path
import sys
import types

from ament_index_python.packages import get_package_prefix, get_package_share_directory
import pytest
import yaml

ROOT = Path(__file__).resolve().parents[1]
LAUNCH = ROOT / 'launch' / 'stack.launch.py'
PKG = 'ros_sphere_robot'


class _Recorded:
    """Stand-in for a launch class: remembers its arguments."""

    def __init__(self, *args, **kwargs):
        self.args, self.kwargs = args, kwargs


class _Configuration(_Recorded):
    def perform(self, context):
        return context.values[self.args[0]]


class _Context:
    def __init__(self, values):
        self.values = values


@pytest.fixture
def launch_module(monkeypatch):
    """Import the launch file with recording stand-ins for launch and launch_ros."""
    mods = {name: types.ModuleType(name) for name in
            ('launch', 'launch.actions', 'launch.substitutions', 'launch_ros',
             'launch_ros.actions')}
    mods['launch'].LaunchDescription = type('LaunchDescription', (_Recorded,), {})
    mods['launch.actions'].DeclareLaunchArgument = type('DeclareLaunchArgument', (_Recorded,), {})
    mods['launch.actions'].OpaqueFunction = type('OpaqueFunction', (_Recorded,), {})
    mods['launch.substitutions'].LaunchConfiguration = _Configuration
    mods['launch_ros.actions'].Node = type('Node', (_Recorded,), {})
    for name, mod in mods.items():
        monkeypatch.setitem(sys.modules, name, mod)
    spec = importlib.util.spec_from_file_location('stack_launch', LAUNCH)
    module = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(module)
    return module


def _arguments(description):
    return {a.args[0]: a.kwargs['default_value'] for a in description.args[0]
            if type(a).__name__ == 'DeclareLaunchArgument'}


def _nodes(module, **values):
    description = module.generate_launch_description()
    context = _Context({**_arguments(description), **values})
    opaque = [a for a in description.args[0] if type(a).__name__ == 'OpaqueFunction']
    assert len(opaque) == 1
    return {n.kwargs['executable']: n for n in opaque[0].kwargs['function'](context)}


def test_launch_file_compiles():
    compile(LAUNCH.read_text(), str(LAUNCH), 'exec')


def test_declares_namespace_params_file_sim_time_and_robot_arguments(launch_module):
    args = _arguments(launch_module.generate_launch_description())
    for name in ('namespace', 'params_file', 'use_sim_time', 'record', 'bag_dir',
                 'shell_radius', 'shell_mass', 'pendulum_mass', 'pendulum_com'):
        assert name in args, f'launch argument {name} missing'
    assert args['use_sim_time'] == 'false' and args['params_file'] == ''


def test_starts_the_four_nodes_and_the_recorder_in_the_namespace(launch_module):
    nodes = _nodes(launch_module, namespace='robot5')
    assert set(nodes) == {'path_input', 'trajectory_generator', 'fat_controller', 'plant_sim',
                          'mcap_recorder'}
    prefix = Path(get_package_prefix(PKG))
    share = Path(get_package_share_directory(PKG))
    for exe, node in nodes.items():
        assert node.kwargs['package'] == PKG and node.kwargs['namespace'] == 'robot5'
        path = prefix / 'lib' / PKG / exe
        assert path.is_file() and os.access(path, os.X_OK), f'{exe} is not installed'
        files = [p for p in node.kwargs['parameters'] if isinstance(p, str)]
        for f in files:
            assert Path(f).is_file() and Path(f).parent == share / 'config'
            keys = yaml.safe_load(Path(f).read_text())
            assert f'/**/{exe}' in keys, f'{f} must configure {exe} in any namespace'
        overrides = node.kwargs['parameters'][-1]
        assert overrides['use_sim_time'] is False
    for exe in ('path_input', 'trajectory_generator', 'plant_sim'):
        assert any(str(p).endswith(f'config/{exe}.yaml')
                   for p in nodes[exe].kwargs['parameters']), f'{exe} gets its config yaml'
    assert not _nodes(launch_module, record='false').get('mcap_recorder'), \
        'record:=false starts no recorder'


def test_params_file_and_robot_arguments_override_in_order(launch_module, tmp_path):
    extra = tmp_path / 'mine.yaml'
    extra.write_text('/**/plant_sim:\n  ros__parameters:\n    robot.shell_mass: 2.0\n')
    nodes = _nodes(launch_module, params_file=str(extra), shell_radius='0.12',
                   use_sim_time='true')
    for exe, node in nodes.items():
        params = node.kwargs['parameters']
        assert str(extra) in params, f'{exe} must get the extra params_file'
        assert params.index(str(extra)) == len(params) - 2, 'after the defaults, before args'
    assert nodes['plant_sim'].kwargs['parameters'][-1]['robot.shell_radius'] == 0.12
    assert nodes['trajectory_generator'].kwargs['parameters'][-1]['robot.shell_radius'] == 0.12
    assert nodes['path_input'].kwargs['parameters'][-1]['robot.shell_radius'] == 0.12
    ctrl = nodes['fat_controller'].kwargs['parameters'][-1]
    assert ctrl['controller.model.shell_radius'] == 0.12, 'the controller model is the robot'
    assert 'robot.shell_mass' not in nodes['plant_sim'].kwargs['parameters'][-1], \
        'an empty robot argument keeps the YAML value'
    plant = nodes['plant_sim'].kwargs['parameters'][-1]
    assert plant['publish_clock'] is True and plant['use_sim_time'] is False, \
        'with sim time the plant is the clock'
    assert nodes['fat_controller'].kwargs['parameters'][-1]['use_sim_time'] is True
