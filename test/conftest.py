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

"""Shared fixtures: every test process gets its own ROS domain; discovery on localhost, UDP."""

import os

import pytest

from ros_sphere_robot.tools.run_stack.dds import dds_overrides

# One DDS world per test process (pytest-xdist is not used): pick a domain from the PID so
# that concurrent test runs on one machine do not hear each other.
os.environ.setdefault('ROS_DOMAIN_ID', str(1 + os.getpid() % 100))
os.environ.setdefault('ROS_AUTOMATIC_DISCOVERY_RANGE', 'LOCALHOST')
# ... over UDP only, the stack's choice (tools/run_stack/dds.py): with LOCALHOST, rmw_fastrtps
# adds Fast DDS's shared memory, which can leave a node restarted after a SIGKILL deaf (a
# restarted path_input never got /clock in a fresh-clone run of test_faults). This process
# and every process it starts (the stack's, the nodes' tests') inherit the profile.
os.environ.update(dds_overrides(os.environ))


@pytest.fixture
def ros_context():
    """Yield an isolated, initialised rclpy context (as rclpy's own tests use), shut down after."""
    import rclpy
    from rclpy.context import Context

    context = Context()
    rclpy.init(context=context)
    try:
        yield context
    finally:
        rclpy.try_shutdown(context=context)
