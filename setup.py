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

"""Build script for the ros_sphere_robot ament_python package."""

from glob import glob

from setuptools import find_packages, setup

PACKAGE = 'ros_sphere_robot'

# ROS executables (`ros2 run ros_sphere_robot <name>`) and command-line tools.
NODES = {
    'path_input': 'path_input_node',
    'trajectory_generator': 'trajectory_generator_node',
    'fat_controller': 'fat_controller_node',
    'plant_sim': 'plant_sim_node',
    'mcap_recorder': 'mcap_recorder_node',
    'mcap_player': 'mcap_player_node',
}
TOOLS = {
    'run_stack': 'run_stack',
    'offline_run': 'offline_run',
    'bag_report': 'bag_report',
    'gp_tables': 'gp_tables',
    'fat_scenarios': 'fat_scenarios',
    'nonsquare_demo': 'nonsquare_demo',
    'continuous_report': 'continuous_report',
}

setup(
    name=PACKAGE,
    version='0.1.0',
    packages=find_packages(exclude=['test', 'test.*', 'bench']),
    data_files=[
        ('share/ament_index/resource_index/packages', ['resource/' + PACKAGE]),
        ('share/' + PACKAGE, ['package.xml']),
        ('share/' + PACKAGE + '/config', glob('config/*.yaml') + glob('config/*.xml')),
        ('share/' + PACKAGE + '/launch', glob('launch/*.launch.py')),
    ],
    install_requires=['setuptools'],
    zip_safe=True,
    maintainer='ros_sphere_robot maintainers',
    maintainer_email='maintainers@ros-sphere-robot.dev',
    description='ROS 2 stack for a pendulum-driven spherical rolling robot.',
    license='Apache-2.0',
    tests_require=['pytest'],
    entry_points={
        'console_scripts': [
            f'{exe} = {PACKAGE}.nodes.{mod}:main' for exe, mod in NODES.items()
        ] + [
            f'{exe} = {PACKAGE}.tools.{mod}:main' for exe, mod in TOOLS.items()
        ],
    },
)
