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
    ros2 launch ros_sphere_robot stack.launch.py namespace:=robot2 params_file:=my.yaml \
        shell_radius:=0.12 use_sim_time:=true record:=false

Starts, in namespace ``namespace``: ``path_input``, ``trajectory_generator``,
``fat_controller``, ``plant_sim`` and (``record:=true``) ``mcap_recorder``, each with its
installed ``config/<node>.yaml``, then ``params_file`` (keys ``/**/<node>`` or
``/<namespace>/<node>``) on top, then the robot-parameter arguments on top of both.

Launch arguments
----------------
namespace        robot namespace (default ``robot1``); all topics are relative to it.
params_file      extra parameter YAML applied after the defaults (default: none).
use_sim_time     ``true``: the plant publishes ``/clock`` (``publish_clock``) and the other
                 nodes follow it (one simulated robot per ROS graph then: ``/clock`` is global).
record           start the MCAP recorder (default ``true``).
bag_dir          directory for the bag (default ``.``).
shell_radius, shell_mass, pendulum_mass, pendulum_com
                 robot parameters [m, kg, kg, m] given to the plant (``robot.*``), the
                 trajectory generator and path input (``robot.*``) and the controller's model
                 (``controller.model.*``); empty (the default) keeps the YAML values. Write
                 floats with a decimal point.
"""

import os

from ament_index_python.packages import get_package_share_directory
from launch import LaunchDescription
from launch.actions import DeclareLaunchArgument, OpaqueFunction
from launch.substitutions import LaunchConfiguration
from launch_ros.actions import Node

PACKAGE = 'ros_sphere_robot'
STACK_NODES = ('path_input', 'trajectory_generator', 'fat_controller', 'plant_sim')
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
_TRUE = ('true', '1', 'yes', 'on')


def _flag(context, name):
    return LaunchConfiguration(name).perform(context).strip().lower() in _TRUE


def _stack(context, *args, **kwargs):
    """Build the node actions once the launch arguments are known."""
    share = get_package_share_directory(PACKAGE)
    namespace = LaunchConfiguration('namespace').perform(context)
    extra = LaunchConfiguration('params_file').perform(context).strip()
    sim = _flag(context, 'use_sim_time')
    robot = {}
    for name in ROBOT_ARGUMENTS:
        text = LaunchConfiguration(name).perform(context).strip()
        if text:
            robot[name] = float(text)
    actions = []
    for exe in STACK_NODES + ((RECORDER,) if _flag(context, 'record') else ()):
        params = []
        default = os.path.join(share, 'config', exe + '.yaml')
        if os.path.isfile(default):
            params.append(default)
        if extra:
            params.append(extra)
        overrides = {'use_sim_time': sim and exe != 'plant_sim'}
        if exe == 'plant_sim':
            overrides['publish_clock'] = sim
        if exe == RECORDER:
            overrides['output_dir'] = LaunchConfiguration('bag_dir').perform(context)
        prefix = ROBOT_PREFIX.get(exe)
        if prefix is not None:
            overrides.update({prefix + k: v for k, v in robot.items()})
        params.append(overrides)
        actions.append(Node(package=PACKAGE, executable=exe, name=exe, namespace=namespace,
                            parameters=params, output='screen', emulate_tty=True))
    return actions


def generate_launch_description():
    """Declare the arguments and the stack."""
    arguments = [
        DeclareLaunchArgument('namespace', default_value='robot1',
                              description='Robot namespace; every topic is relative to it.'),
        DeclareLaunchArgument('params_file', default_value='',
                              description='Extra parameter YAML applied after the defaults.'),
        DeclareLaunchArgument('use_sim_time', default_value='false',
                              description='true: the plant publishes /clock, the others '
                                          'follow it.'),
        DeclareLaunchArgument('record', default_value='true',
                              description='Start the MCAP recorder.'),
        DeclareLaunchArgument('bag_dir', default_value='.',
                              description='Directory in which the recorder creates its bag.'),
    ] + [DeclareLaunchArgument(name, default_value='',
                               description=f'Robot parameter: {text}; empty keeps the YAML.')
         for name, text in ROBOT_ARGUMENTS.items()]
    return LaunchDescription(arguments + [OpaqueFunction(function=_stack)])
