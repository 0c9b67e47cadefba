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
Launch one robot's stack (for a full ROS 2 install; ``launch`` is not installable here).

    ros2 launch ros_sphere_robot stack.launch.py namespace:=robot1
    ros2 launch ros_sphere_robot stack.launch.py namespace:=robot2 use_sim_time:=true
    ros2 launch ros_sphere_robot stack.launch.py namespace:=robot3 lockstep:=true \
        real_time_factor:=2.0 params_file:=my.yaml shell_radius:=0.12 bag_dir:=/data/bags

Starts, in namespace ``namespace``: ``path_input``, ``trajectory_generator``,
``fat_controller``, ``plant_sim`` and (``record:=true``) ``mcap_recorder``, each with its
installed ``config/<node>.yaml``, then ``params_file`` (keys ``/**/<node>`` or
``/<namespace>/<node>``) on top, then the parameters the arguments set on top of both.

Time modes
----------
wall clock (the default)
    The launch file sets no time parameter: every node runs on wall-clock time with its
    configured defaults (the YAMLs and ``params_file`` decide, e.g. ``trigger_on_state``).
simulated time: ``use_sim_time:=true`` or ``lockstep:=true``
    ``use_sim_time:=true`` implies the plant is the clock, in lockstep unless
    ``lockstep:=false``. The plant gets ``publish_clock: true`` and ``real_time_factor``;
    every other node (the recorder too) gets ``use_sim_time: true``; every node has ``/clock``
    remapped to ``/<namespace>/clock``, so several robots keep separate clocks (as
    ``run_stack`` does). In lockstep (reproducible runs, what ``run_stack`` runs) the plant
    also gets ``lockstep: true`` (each step waits for the controller's command) and the
    controller ``trigger_on_state: true`` (a command for every state).
    ``use_sim_time:=true lockstep:=false``: the plant's clock runs free at
    ``real_time_factor``.

Recording
---------
The recorder gets ``output_dir: <bag_dir>``, ``bag_prefix: <namespace>`` (slashes as ``_``)
and ``bag_subdir: bag``, and creates a new run directory per run with the bag in it, the
layout of ``run_stack`` (``bags/run_stack_<date>_<id>/bag/``, beside its process logs), e.g.
``namespace:=robot1`` (``bag_dir`` default ``bags``, relative to the working directory of
``ros2 launch``)::

    bags/robot1_2026_12_17-11_14_19/bag/    (metadata.yaml and the .mcap file)
    ros2 bag play bags/robot1_2026_12_17-11_14_19/bag

Launch arguments
----------------
namespace        robot namespace (default ``robot1``); all topics are relative to it.
params_file      extra parameter YAML applied after the defaults (default: none).
use_sim_time     ``true``: simulated time from the plant (default ``false``), see above.
lockstep         ``true``: simulated time in lockstep (default: the value of
                 ``use_sim_time``, so ``false`` unless ``use_sim_time:=true``).
real_time_factor simulated seconds per wall second of the plant's clock (default ``1.0``;
                 an upper bound in lockstep); used with simulated time only.
record           start the MCAP recorder (default ``true``).
bag_dir          directory in which the recorder creates ``<namespace>_<date>-<time>/bag/``
                 (default ``bags``).
mode             how contact paths are rolled: ``polyline`` or ``continuous`` (no stops, a
                 smoothed curve), given to path_input and trajectory_generator alike
                 (``mode``); empty (the default) keeps the YAML values.
shell_radius, shell_mass, pendulum_mass, pendulum_com
                 robot parameters [m, kg, kg, m] given to the plant, the trajectory generator
                 and path input (``robot.*``) and the controller's model
                 (``controller.model.*``); empty (the default) keeps the YAML values.
"""

import os

from ament_index_python.packages import get_package_share_directory
from launch import LaunchDescription
from launch.actions import DeclareLaunchArgument, OpaqueFunction
from launch.substitutions import LaunchConfiguration
from launch_ros.actions import Node
from ros_sphere_robot.core.paths import PLAN_MODES
from ros_sphere_robot.tools.run_stack import dds_overrides

PACKAGE = 'ros_sphere_robot'
STACK_NODES = ('path_input', 'trajectory_generator', 'fat_controller', 'plant_sim')
PLANT = 'plant_sim'
CONTROLLER = 'fat_controller'
RECORDER = 'mcap_recorder'
ROBOT_ARGUMENTS = {
    'shell_radius': 'shell radius R [m]',
    'shell_mass': 'shell mass m [kg]',
    'pendulum_mass': 'pendulum mass m_p [kg]',
    'pendulum_com': 'distance l_c of the pendulum COM from the centre [m]',
}
# Where each node keeps its robot model.
ROBOT_PREFIX = {'path_input': 'robot.', 'trajectory_generator': 'robot.',
                'plant_sim': 'robot.', 'fat_controller': 'controller.model.'}
# The nodes that take the mode argument (the same value: they must agree).
MODE_NODES = ('path_input', 'trajectory_generator')
_TRUE = ('true', '1', 'yes', 'on')
_FALSE = ('false', '0', 'no', 'off')


def _text(context, name):
    return LaunchConfiguration(name).perform(context).strip()


def _flag(context, name):
    text = _text(context, name).lower()
    if text not in _TRUE + _FALSE:
        raise ValueError(f'launch argument {name}: expected true or false, got {text!r}')
    return text in _TRUE


def _float(context, name):
    text = _text(context, name)
    try:
        return float(text)
    except ValueError:
        raise ValueError(f'launch argument {name}: expected a number, got {text!r}') from None


def _time_parameters(exe, lockstep, real_time_factor):
    """Return the parameters of one node on simulated time (the plant is the clock)."""
    if exe == PLANT:
        params = {'publish_clock': True, 'real_time_factor': real_time_factor}
        if lockstep:
            params['lockstep'] = True
        return params
    params = {'use_sim_time': True}
    if lockstep and exe == CONTROLLER:
        # Lockstep waits for the command computed from each state: the controller must
        # compute on every state, not on a timer of the clock it is holding back.
        params['trigger_on_state'] = True
    return params


def _transport_env():
    """
    Return the nodes' DDS variables: Fast DDS over UDP only, whatever the discovery range.

    run_stack's choice (``tools.run_stack.dds``, where the reasons are: Fast DDS 2.14's shared
    memory can leave a node restarted after a crash receiving nothing, and can stall
    publishers for 333 ms when a participant joins); an environment that chose its own
    transport, profile or static peers is left alone.
    """
    return dds_overrides(os.environ)


def _stack(context, *args, **kwargs):
    """Build the node actions once the launch arguments are known."""
    share = get_package_share_directory(PACKAGE)
    namespace = _text(context, 'namespace')
    extra = _text(context, 'params_file')
    sim_time = _flag(context, 'use_sim_time')  # first: lockstep's default is its value
    lockstep = _flag(context, 'lockstep')
    sim = sim_time or lockstep
    robot = {name: _float(context, name) for name in ROBOT_ARGUMENTS if _text(context, name)}
    mode = _text(context, 'mode')
    if mode and mode not in PLAN_MODES:
        raise ValueError(f'launch argument mode: expected one of {", ".join(PLAN_MODES)}, '
                         f'got {mode!r}')
    ns = namespace.strip('/')
    remappings = [('/clock', f'/{ns}/clock')] if sim and ns else []
    actions = []
    for exe in STACK_NODES + ((RECORDER,) if _flag(context, 'record') else ()):
        params = []
        default = os.path.join(share, 'config', exe + '.yaml')
        if os.path.isfile(default):
            params.append(default)
        if extra:
            params.append(extra)
        overrides = {}
        if sim:
            overrides.update(_time_parameters(exe, lockstep, _float(context, 'real_time_factor')))
        if exe == RECORDER:
            overrides['output_dir'] = _text(context, 'bag_dir')
            overrides['bag_prefix'] = ns.replace('/', '_') or 'rosbag2'
            overrides['bag_subdir'] = 'bag'
        if mode and exe in MODE_NODES:
            overrides['mode'] = mode
        prefix = ROBOT_PREFIX.get(exe)
        if prefix is not None:
            overrides.update({prefix + k: v for k, v in robot.items()})
        if overrides:
            params.append(overrides)
        actions.append(Node(package=PACKAGE, executable=exe, name=exe, namespace=namespace,
                            parameters=params, remappings=remappings, output='screen',
                            emulate_tty=True, additional_env=_transport_env()))
    return actions


def generate_launch_description():
    """Declare the arguments and the stack."""
    arguments = [
        DeclareLaunchArgument('namespace', default_value='robot1',
                              description='Robot namespace; every topic is relative to it.'),
        DeclareLaunchArgument('params_file', default_value='',
                              description='Extra parameter YAML applied after the defaults.'),
        DeclareLaunchArgument('use_sim_time', default_value='false',
                              description='true: the plant is the clock (/clock in the '
                                          'namespace), in lockstep unless lockstep:=false.'),
        # The default is use_sim_time's value: use_sim_time:=true alone means lockstep.
        DeclareLaunchArgument('lockstep', default_value=LaunchConfiguration('use_sim_time'),
                              description='true: simulated time, each plant step waits for '
                                          'the controller (reproducible runs). Default: '
                                          'use_sim_time.'),
        DeclareLaunchArgument('real_time_factor', default_value='1.0',
                              description='Simulated seconds per wall second of the plant '
                                          'clock (simulated time only).'),
        DeclareLaunchArgument('record', default_value='true',
                              description='Start the MCAP recorder.'),
        DeclareLaunchArgument('bag_dir', default_value='bags',
                              description='Directory in which the recorder creates '
                                          '<namespace>_<date>-<time>/bag/.'),
        DeclareLaunchArgument('mode', default_value='',
                              description='polyline or continuous: how path_input and '
                                          'trajectory_generator roll paths; empty keeps the '
                                          'YAML.'),
    ] + [DeclareLaunchArgument(name, default_value='',
                               description=f'Robot parameter: {text}; empty keeps the YAML.')
         for name, text in ROBOT_ARGUMENTS.items()]
    return LaunchDescription(arguments + [OpaqueFunction(function=_stack)])
