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
launch/stack.launch.py: which node parameters each launch argument sets.

``launch`` and ``launch_ros`` are not installable here, so the test replaces the five names the
file imports (``LaunchDescription``, ``DeclareLaunchArgument``, ``OpaqueFunction``,
``LaunchConfiguration``, ``Node``) by a recording test double, injected into ``sys.modules``
for the test only: each class remembers the arguments it was given, and
``LaunchConfiguration.perform(context)`` looks its name up in a dict of argument values (the
declared defaults, in declaration order, under the given ones). Nothing is launched. The file's
own logic then runs, and for given argument values the test reads the nodes it would start:
executable, namespace, parameter files, parameter overrides and remappings.

Each argument is checked by difference: the nodes built with the argument set are compared
with the nodes built without it, and the parameters / remappings that changed must be exactly
the ones the argument names (so an argument that stops reaching a node, or reaches one it
should not, fails). Every parameter the file sets must be one its node declares, with the
declared type.
"""

import importlib.util
import os
from pathlib import Path
import sys
import types

from ament_index_python.packages import get_package_prefix, get_package_share_directory
import pytest
from ros_sphere_robot.core.controller import ControllerParams
from ros_sphere_robot.core.model import SphereParams
from ros_sphere_robot.core.parameters import iter_specs
from ros_sphere_robot.params.fat_controller import FatControllerParams
from ros_sphere_robot.params.mcap_recorder import RecorderParams
from ros_sphere_robot.params.path_input import PathInputParams
from ros_sphere_robot.params.plant_sim import PlantSimParams
from ros_sphere_robot.params.trajectory_generator import GeneratorParams
import yaml

ROOT = Path(__file__).resolve().parents[1]
LAUNCH = ROOT / 'launch' / 'stack.launch.py'
PKG = 'ros_sphere_robot'
STACK = ('path_input', 'trajectory_generator', 'fat_controller', 'plant_sim')
ALL = STACK + ('mcap_recorder',)
ROBOT_KEY = {'plant_sim': 'robot.', 'trajectory_generator': 'robot.', 'path_input': 'robot.',
             'fat_controller': 'controller.model.'}
# The parameter dataclasses each node declares (as in its constructor), for the names the
# launch file may set; use_sim_time is declared by every rclpy node.
DECLARED = {
    'plant_sim': ((PlantSimParams, ''), (SphereParams, 'robot.')),
    'fat_controller': ((FatControllerParams, ''), (ControllerParams, 'controller.')),
    'trajectory_generator': ((GeneratorParams, ''), (SphereParams, 'robot.')),
    'path_input': ((PathInputParams, ''), (SphereParams, 'robot.')),
    'mcap_recorder': ((RecorderParams, ''),),
}
SIM_TIME = {'plant_sim': {'publish_clock': True, 'real_time_factor': 1.0},
            **{exe: {'use_sim_time': True} for exe in ALL if exe != 'plant_sim'}}


class _Recorded:
    """Test double of a launch class: remembers its arguments, does nothing."""

    def __init__(self, *args, **kwargs):
        self.args, self.kwargs = args, kwargs


class _Configuration(_Recorded):
    """Test double of LaunchConfiguration: the value of a declared argument."""

    def perform(self, context):
        return context[self.args[0]]  # KeyError: the file reads an undeclared argument


@pytest.fixture
def launch_module(monkeypatch):
    """Import the launch file with the recording test double of launch and launch_ros."""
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


def _declared(description):
    return [a for a in description.args[0] if type(a).__name__ == 'DeclareLaunchArgument']


def _context(description, values):
    """Argument values as launch sets them: each declaration in order, given over default."""
    unknown = set(values) - {a.args[0] for a in _declared(description)}
    assert not unknown, f'not declared: {unknown}'
    context = {}
    for arg in _declared(description):
        name, default = arg.args[0], arg.kwargs['default_value']
        context[name] = values.get(name, default if isinstance(default, str)
                                   else default.perform(context))
    return context


def _nodes(module, **values):
    description = module.generate_launch_description()
    opaque = [a for a in description.args[0] if type(a).__name__ == 'OpaqueFunction']
    assert len(opaque) == 1
    nodes = opaque[0].kwargs['function'](_context(description, values))
    return {n.kwargs['executable']: n for n in nodes}


def _effects(module, **values):
    """``{(exe, what, key): value}`` of every node: parameters, files, remaps, namespace."""
    out = {}
    for exe, node in _nodes(module, **values).items():
        out[exe, 'namespace', ''] = node.kwargs['namespace']
        for i, p in enumerate(node.kwargs['parameters']):
            if isinstance(p, dict):
                out.update({(exe, 'param', k): v for k, v in p.items()})
            else:
                out[exe, 'file', i] = p
        out.update({(exe, 'remap', a): b for a, b in node.kwargs.get('remappings') or ()})
    return out


def _changed(module, base, **values):
    """Return what setting ``values`` changes relative to the launch with ``base``."""
    before, after = _effects(module, **base), _effects(module, **base, **values)
    return {k: after.get(k) for k in before.keys() | after.keys()
            if before.get(k, '<unset>') != after.get(k, '<unset>')}


def _params(spec):
    return {(exe, 'param', k): v for exe, d in spec.items() for k, v in d.items()}


def _remaps(target, nodes=ALL):
    return {(exe, 'remap', '/clock'): target for exe in nodes}


def test_launch_file_compiles():
    compile(LAUNCH.read_text(), str(LAUNCH), 'exec')


def test_declares_the_arguments_with_their_defaults(launch_module):
    description = launch_module.generate_launch_description()
    context = _context(description, {})
    assert context == {
        'namespace': 'robot1', 'params_file': '', 'use_sim_time': 'false', 'lockstep': 'false',
        'real_time_factor': '1.0', 'record': 'true', 'bag_dir': 'bags', 'mode': '',
        'shell_radius': '',
        'shell_mass': '', 'pendulum_mass': '', 'pendulum_com': ''}
    assert _context(description, {'use_sim_time': 'true'})['lockstep'] == 'true', \
        'lockstep defaults to use_sim_time: use_sim_time:=true alone runs in lockstep'
    for arg in _declared(description):
        assert arg.kwargs.get('description'), f'{arg.args[0]} needs a description'


def test_starts_the_four_nodes_and_the_recorder_in_the_namespace(launch_module):
    nodes = _nodes(launch_module, namespace='robot5')
    assert set(nodes) == set(ALL)
    prefix = Path(get_package_prefix(PKG))
    share = Path(get_package_share_directory(PKG))
    for exe, node in nodes.items():
        assert node.kwargs['package'] == PKG and node.kwargs['namespace'] == 'robot5'
        assert node.kwargs['name'] == exe
        path = prefix / 'lib' / PKG / exe
        assert path.is_file() and os.access(path, os.X_OK), f'{exe} is not installed'
        files = [p for p in node.kwargs['parameters'] if isinstance(p, str)]
        for f in files:
            assert Path(f).is_file() and Path(f).parent == share / 'config'
            keys = yaml.safe_load(Path(f).read_text())
            assert f'/**/{exe}' in keys, f'{f} must configure {exe} in any namespace'
    for exe in STACK:
        assert nodes[exe].kwargs['parameters'][0] == str(share / 'config' / f'{exe}.yaml'), \
            f'{exe} gets its config yaml first'


def test_wall_clock_default_sets_no_time_parameter(launch_module):
    """By default the nodes run on wall-clock time with their own defaults, nothing forced."""
    effects = _effects(launch_module)
    forced = {k: v for k, v in effects.items() if k[1] in ('param', 'remap')}
    assert forced == {('mcap_recorder', 'param', 'output_dir'): 'bags',
                      ('mcap_recorder', 'param', 'bag_prefix'): 'robot1',
                      ('mcap_recorder', 'param', 'bag_subdir'): 'bag'}, \
        'the wall-clock launch passes no time, lockstep or trigger parameter and no remap'


# (base arguments, the arguments set on top, what they must change and nothing else);
# None: the entry disappears.
CASES = [
    ({}, {'namespace': 'robot7'},
     {**{(exe, 'namespace', ''): 'robot7' for exe in ALL},
      ('mcap_recorder', 'param', 'bag_prefix'): 'robot7'}),
    ({'use_sim_time': 'true'}, {'namespace': '/fleet/robot7'},
     {**{(exe, 'namespace', ''): '/fleet/robot7' for exe in ALL},
      ('mcap_recorder', 'param', 'bag_prefix'): 'fleet_robot7',
      **_remaps('/fleet/robot7/clock')}),
    ({}, {'shell_radius': '0.12'}, _params({e: {p + 'shell_radius': 0.12}
                                            for e, p in ROBOT_KEY.items()})),
    ({}, {'shell_mass': '2'}, _params({e: {p + 'shell_mass': 2.0}
                                       for e, p in ROBOT_KEY.items()})),
    ({}, {'pendulum_mass': '1.25'}, _params({e: {p + 'pendulum_mass': 1.25}
                                             for e, p in ROBOT_KEY.items()})),
    ({}, {'pendulum_com': '0.05'}, _params({e: {p + 'pendulum_com': 0.05}
                                            for e, p in ROBOT_KEY.items()})),
    ({}, {'use_sim_time': 'true'},
     {**_params(SIM_TIME), **_remaps('/robot1/clock'),
      **_params({'plant_sim': {'lockstep': True}, 'fat_controller': {'trigger_on_state': True}})}),
    ({}, {'use_sim_time': 'true', 'lockstep': 'false'},
     {**_params(SIM_TIME), **_remaps('/robot1/clock')}),
    ({}, {'lockstep': 'true'},
     {**_params(SIM_TIME), **_remaps('/robot1/clock'),
      **_params({'plant_sim': {'lockstep': True}, 'fat_controller': {'trigger_on_state': True}})}),
    ({'use_sim_time': 'true'}, {'lockstep': 'false'},
     _params({'plant_sim': {'lockstep': None}, 'fat_controller': {'trigger_on_state': None}})),
    ({}, {'real_time_factor': '2.5'}, {}),
    ({'lockstep': 'true'}, {'real_time_factor': '2.5'},
     _params({'plant_sim': {'real_time_factor': 2.5}})),
    ({}, {'bag_dir': '/data/bags'}, _params({'mcap_recorder': {'output_dir': '/data/bags'}})),
    ({}, {'mode': 'continuous'}, _params({'path_input': {'mode': 'continuous'},
                                          'trajectory_generator': {'mode': 'continuous'}})),
    ({}, {'record': 'false'},
     {('mcap_recorder', what, key): None for what, key in
      (('namespace', ''), ('param', 'output_dir'), ('param', 'bag_prefix'),
       ('param', 'bag_subdir'))}),
]


@pytest.mark.parametrize('base, values, expected', CASES, ids=[
    ' '.join(f'{k}:={v}' for k, v in values.items()) + (' on ' + ' '.join(
        f'{k}:={v}' for k, v in base.items()) if base else '') for base, values, _ in CASES])
def test_each_argument_reaches_exactly_its_parameters(launch_module, base, values, expected):
    changed = _changed(launch_module, base, **values)
    missing = {k: v for k, v in expected.items() if changed.get(k, '<unset>') != v}
    extra = {k: v for k, v in changed.items() if k not in expected}
    assert not missing and not extra, (
        f'{values} (on {base or "the defaults"}) must set exactly the listed parameters; '
        f'not set as expected: {missing}; set but not expected: {extra}')


def test_params_file_comes_after_the_defaults_and_before_the_arguments(launch_module, tmp_path):
    extra = tmp_path / 'mine.yaml'
    extra.write_text('/**/plant_sim:\n  ros__parameters:\n    robot.shell_mass: 2.0\n')
    changed = _changed(launch_module, {'shell_radius': '0.12'}, params_file=str(extra))
    assert set(changed) == {(exe, 'file', 1) for exe in STACK} | {('mcap_recorder', 'file', 0)}
    for exe, node in _nodes(launch_module, params_file=str(extra), shell_radius='0.12',
                            use_sim_time='true').items():
        params = node.kwargs['parameters']
        assert params.index(str(extra)) == len(params) - 2, \
            f'{exe}: the params_file after the installed yaml, before the arguments'
        assert isinstance(params[-1], dict)


@pytest.mark.parametrize('values', [{}, {'use_sim_time': 'true'}, {'mode': 'continuous'},
                                    {'use_sim_time': 'true', 'lockstep': 'false'},
                                    {'shell_radius': '1', 'shell_mass': '2', 'pendulum_mass': '3',
                                     'pendulum_com': '0.5'}])
def test_every_parameter_set_is_declared_by_its_node_with_its_type(launch_module, values):
    declared = {exe: {name: tp for cls, prefix in classes
                      for name, tp, _, _ in iter_specs(cls, prefix)}
                for exe, classes in DECLARED.items()}
    for (exe, what, key), value in _effects(launch_module, **values).items():
        if what != 'param':
            continue
        tp = bool if key == 'use_sim_time' else declared[exe].get(key)
        assert tp is not None, f'{exe} declares no parameter {key}'
        assert type(value) is tp, \
            f'{exe} {key}: {value!r} must be a {tp.__name__} (ROS refuses a mistyped value)'


@pytest.mark.parametrize('name, value', [('lockstep', 'maybe'), ('use_sim_time', 'ture'),
                                         ('record', ''), ('shell_radius', 'big'),
                                         ('real_time_factor', 'fast'), ('mode', 'zigzag')])
def test_a_malformed_argument_is_an_error_naming_it(launch_module, name, value):
    values = {name: value, 'use_sim_time': 'true'} if name == 'real_time_factor' \
        else {name: value}
    with pytest.raises(ValueError, match=name):
        _nodes(launch_module, **values)


def test_the_nodes_get_the_stacks_dds_environment_unless_the_environment_chooses(
        launch_module, monkeypatch):
    from ros_sphere_robot.tools.run_stack import dds_overrides
    for key in ('FASTDDS_BUILTIN_TRANSPORTS', 'FASTRTPS_DEFAULT_PROFILES_FILE',
                'ROS_STATIC_PEERS', 'ROS_LOCALHOST_ONLY'):
        monkeypatch.delenv(key, raising=False)
    for scope in ('SUBNET', 'LOCALHOST'):
        monkeypatch.setenv('ROS_AUTOMATIC_DISCOVERY_RANGE', scope)
        expected = dds_overrides({'ROS_AUTOMATIC_DISCOVERY_RANGE': scope})
        assert expected['FASTDDS_BUILTIN_TRANSPORTS'] == 'UDPv4'
        for exe, node in _nodes(launch_module).items():
            assert node.kwargs['additional_env'] == expected, (scope, exe)
    monkeypatch.setenv('FASTDDS_BUILTIN_TRANSPORTS', 'SHM')
    for exe, node in _nodes(launch_module).items():
        assert node.kwargs['additional_env'] == {}, f'{exe}: the user chose'
