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
The DDS environment of the stack's processes: Fast DDS over UDP, whatever the discovery range.

Fast DDS 2.14's shared-memory transport (Jazzy's, on by default beside UDP) can leave a node
restarted after a crash receiving nothing: a fat_controller, a path_input restarted after a
SIGKILL got not even ``/clock`` (eProsima/Fast-DDS#5053, #5469; "does not exist when using
UDP"), and its port health check can stall publishers for 333 ms when a participant joins
(eProsima/Fast-DDS#6535). So the stack's processes run UDP only:

* by default (``ROS_AUTOMATIC_DISCOVERY_RANGE`` unset or ``SUBNET``):
  ``FASTDDS_BUILTIN_TRANSPORTS=UDPv4``;
* with ``ROS_AUTOMATIC_DISCOVERY_RANGE=LOCALHOST`` (or the deprecated ``ROS_LOCALHOST_ONLY=1``)
  that variable is not enough: rmw_fastrtps then builds the transports itself and always adds
  shared memory. The nodes get the same localhost-only discovery from a Fast DDS profile
  instead (``config/fastdds_localhost_udp.xml``: unicast to 127.0.0.1, participants 0-31, no
  multicast, UDP only) with ``ROS_AUTOMATIC_DISCOVERY_RANGE=SYSTEM_DEFAULT``, so that
  rmw_fastrtps leaves the participant to the profile. They still talk to LOCALHOST
  participants (a ``ros2 topic echo`` in a shell), over UDP;
* an environment that chooses its own transport (``FASTDDS_BUILTIN_TRANSPORTS``) or profile
  (``FASTRTPS_DEFAULT_PROFILES_FILE``), or static peers (``ROS_STATIC_PEERS``, which only
  the LOCALHOST and SUBNET ranges apply), is left as it is.

:func:`dds_overrides` is what :class:`~ros_sphere_robot.tools.run_stack.supervisor.Stack`,
the launch file (its nodes' ``additional_env``) and the test suite's ``conftest.py`` apply.
"""

from __future__ import annotations

import os
from pathlib import Path as FsPath
from typing import Mapping

__all__ = ['LOCALHOST_UDP_PROFILE', 'dds_overrides', 'localhost_udp_profile']

#: The profile's file name in the package's ``share/<package>/config``.
LOCALHOST_UDP_PROFILE = 'fastdds_localhost_udp.xml'
_PACKAGE = 'ros_sphere_robot'
_USER_CHOICES = ('FASTDDS_BUILTIN_TRANSPORTS', 'FASTRTPS_DEFAULT_PROFILES_FILE',
                 'ROS_STATIC_PEERS')


def localhost_udp_profile() -> FsPath:
    """Return the installed ``share/ros_sphere_robot/config/fastdds_localhost_udp.xml``."""
    from ament_index_python.packages import get_package_share_directory
    return FsPath(get_package_share_directory(_PACKAGE)) / 'config' / LOCALHOST_UDP_PROFILE


def _localhost(environ: Mapping[str, str]) -> bool:
    return (environ.get('ROS_AUTOMATIC_DISCOVERY_RANGE', '') == 'LOCALHOST'
            or environ.get('ROS_LOCALHOST_ONLY', '') == '1')


def dds_overrides(environ: Mapping[str, str] | None = None) -> dict[str, str]:
    """
    Return the variables to set in a node's environment for Fast DDS over UDP only.

    Parameters
    ----------
    environ : mapping, optional
        The environment the nodes would inherit (default ``os.environ``).

    Returns
    -------
    dict of str to str
        ``{}`` when the environment chose a transport, profile or static peers;
        ``{'FASTDDS_BUILTIN_TRANSPORTS': 'UDPv4'}`` for the SUBNET range; for LOCALHOST also
        ``ROS_AUTOMATIC_DISCOVERY_RANGE=SYSTEM_DEFAULT``, ``ROS_LOCALHOST_ONLY`` emptied (rcl
        reads an empty value as unset) and ``FASTRTPS_DEFAULT_PROFILES_FILE`` the profile.

    """
    env = os.environ if environ is None else environ
    if any(env.get(key) for key in _USER_CHOICES):
        return {}
    overrides = {'FASTDDS_BUILTIN_TRANSPORTS': 'UDPv4'}
    if _localhost(env):
        overrides.update({'ROS_AUTOMATIC_DISCOVERY_RANGE': 'SYSTEM_DEFAULT',
                          'ROS_LOCALHOST_ONLY': '',
                          'FASTRTPS_DEFAULT_PROFILES_FILE': str(localhost_udp_profile())})
    return overrides
