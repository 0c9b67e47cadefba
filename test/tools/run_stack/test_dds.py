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
run_stack.dds: the stack's processes run Fast DDS over UDP only, whatever the discovery range.

The choices as functions of the environment, then what they do in real processes: a node in
the LOCALHOST environment rmw_fastrtps builds maps Fast DDS shared memory (the control: what
the suite and users with LOCALHOST had before), the same node in the overridden environment
maps none, and two such nodes still find each other and exchange messages.
"""

import os
import selectors
import subprocess
import sys
import time

import pytest

from ros_sphere_robot.tools.run_stack.dds import (dds_overrides, LOCALHOST_UDP_PROFILE,
                                                  localhost_udp_profile)

UDP = {'FASTDDS_BUILTIN_TRANSPORTS': 'UDPv4'}
WALL_CAP_S = 120.0    # only a process that never discovers its peer gets there


def test_the_subnet_range_gets_fast_dds_builtin_udp():
    assert dds_overrides({}) == UDP
    assert dds_overrides({'ROS_AUTOMATIC_DISCOVERY_RANGE': 'SUBNET'}) == UDP
    assert dds_overrides({'ROS_LOCALHOST_ONLY': '0'}) == UDP


@pytest.mark.parametrize('localhost', [{'ROS_AUTOMATIC_DISCOVERY_RANGE': 'LOCALHOST'},
                                       {'ROS_LOCALHOST_ONLY': '1'}])
def test_the_localhost_range_gets_the_udp_profile_with_the_system_default_range(localhost):
    assert dds_overrides(localhost) == {
        'FASTDDS_BUILTIN_TRANSPORTS': 'UDPv4', 'ROS_AUTOMATIC_DISCOVERY_RANGE': 'SYSTEM_DEFAULT',
        'ROS_LOCALHOST_ONLY': '', 'FASTRTPS_DEFAULT_PROFILES_FILE': str(localhost_udp_profile())}


def test_the_profile_is_installed_in_the_share_directory():
    path = localhost_udp_profile()
    assert path.name == LOCALHOST_UDP_PROFILE and path.parent.name == 'config'
    text = path.read_text()
    assert '<useBuiltinTransports>false</useBuiltinTransports>' in text
    assert '<type>UDPv4</type>' in text and '<address>127.0.0.1</address>' in text


@pytest.mark.parametrize('choice', ['FASTDDS_BUILTIN_TRANSPORTS', 'FASTRTPS_DEFAULT_PROFILES_FILE',
                                    'ROS_STATIC_PEERS'])
def test_an_environment_that_chose_its_transport_profile_or_peers_is_left_alone(choice):
    assert dds_overrides({choice: 'x', 'ROS_AUTOMATIC_DISCOVERY_RANGE': 'LOCALHOST'}) == {}
    assert dds_overrides({choice: '', 'ROS_AUTOMATIC_DISCOVERY_RANGE': 'SUBNET'}) == UDP, \
        'an empty value is no choice'


# A node that publishes and listens on one topic; it prints READY once its entities exist and
# HEARD when it received a message from another process, then waits for stdin to close.
_NODE = r"""
import sys, threading
import rclpy
from rclpy.executors import SingleThreadedExecutor
from std_msgs.msg import String
rclpy.init()
node = rclpy.create_node('dds_probe_' + sys.argv[1])
pub = node.create_publisher(String, 'dds_probe', 10)
heard = threading.Event()
def on_msg(msg):
    if msg.data != sys.argv[1] and not heard.is_set():
        heard.set()
        print('HEARD', flush=True)
node.create_subscription(String, 'dds_probe', on_msg, 10)
node.create_timer(0.05, lambda: pub.publish(String(data=sys.argv[1])))
executor = SingleThreadedExecutor()
executor.add_node(node)
threading.Thread(target=executor.spin, daemon=True).start()
print('READY', flush=True)
sys.stdin.read()
"""


def _start(name, env):
    return subprocess.Popen([sys.executable, '-c', _NODE, name], stdin=subprocess.PIPE,
                            stdout=subprocess.PIPE, text=True, env=env)


def _wait_line(proc, line):
    """Read stdout until ``line`` (True), its end or ``WALL_CAP_S`` (False)."""
    deadline = time.monotonic() + WALL_CAP_S
    with selectors.DefaultSelector() as selector:
        selector.register(proc.stdout, selectors.EVENT_READ)
        while time.monotonic() < deadline:
            if not selector.select(deadline - time.monotonic()):
                continue
            got = proc.stdout.readline()
            if not got:
                return False
            if got.strip() == line:
                return True
    return False


def _maps_shared_memory(pid):
    with open(f'/proc/{pid}/maps') as maps:
        return any('/dev/shm/fastrtps_' in row for row in maps)


def _stop(*procs):
    for proc in procs:
        try:
            proc.stdin.close()
            proc.wait(30.0)
        except (OSError, subprocess.TimeoutExpired):
            proc.kill()
            proc.wait(10.0)


def _localhost_env():
    env = {k: v for k, v in os.environ.items()
           if k not in ('FASTDDS_BUILTIN_TRANSPORTS', 'FASTRTPS_DEFAULT_PROFILES_FILE',
                        'ROS_STATIC_PEERS', 'ROS_LOCALHOST_ONLY')}
    env['ROS_AUTOMATIC_DISCOVERY_RANGE'] = 'LOCALHOST'
    return env


@pytest.mark.integration
def test_rmw_fastrtps_localhost_maps_shared_memory_even_when_udp_is_asked():
    """The control: FASTDDS_BUILTIN_TRANSPORTS=UDPv4 alone does not keep LOCALHOST off SHM."""
    env = dict(_localhost_env(), FASTDDS_BUILTIN_TRANSPORTS='UDPv4')
    proc = _start('control', env)
    try:
        assert _wait_line(proc, 'READY')
        assert _maps_shared_memory(proc.pid), 'rmw_fastrtps changed: the override may be moot'
    finally:
        _stop(proc)


@pytest.mark.integration
def test_the_overridden_localhost_environment_runs_udp_only_and_peers_still_meet():
    base = _localhost_env()
    env = dict(base, **dds_overrides(base))
    a, b = _start('a', env), _start('b', env)
    try:
        assert _wait_line(a, 'READY') and _wait_line(b, 'READY')
        assert not _maps_shared_memory(a.pid) and not _maps_shared_memory(b.pid)
        assert _wait_line(a, 'HEARD') and _wait_line(b, 'HEARD'), 'the two never met'
    finally:
        _stop(a, b)
