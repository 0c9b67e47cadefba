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

"""adapters/plan_wire.py: serialized planned trajectories decoded without message objects."""

import numpy as np
import pytest
from rclpy.serialization import serialize_message
from ros_sphere_robot.adapters.plan_wire import decode_joint_trajectory, decode_shell_trajectory
from ros_sphere_robot.adapters.trajectory import (arrays_to_trajectory, messages_to_trajectory,
                                                  trajectory_to_joint_trajectory,
                                                  trajectory_to_shell_trajectory)
from ros_sphere_robot.core.errors import InvalidInputError
from ros_sphere_robot.core.model import SphereParams, SphereState
from ros_sphere_robot.core.planner import PlanLimits
from ros_sphere_robot.core.reference import plan_polyline

P = SphereParams()
START_NS = 1_234_567_890_123


@pytest.fixture(scope='module')
def messages():
    traj = plan_polyline(SphereState(), [(0.3, 0.0), (0.3, 0.2)], P,
                         PlanLimits(max_swing_rad=0.2, max_swing_rate_rad_s=2.0))
    samples = traj.sample_rate(200.0)
    return (trajectory_to_joint_trajectory(samples, START_NS, 'odom'),
            trajectory_to_shell_trajectory(samples, START_NS, P.shell_radius, 'odom'))


def test_decoded_arrays_equal_the_message_fields(messages):
    joints, shell = messages
    j = decode_joint_trajectory(serialize_message(joints))
    s = decode_shell_trajectory(serialize_message(shell))
    assert j.stamp_ns == s.stamp_ns == START_NS
    assert j.frame_id == s.frame_id == 'odom'
    assert j.joint_names == tuple(joints.joint_names)
    assert s.joint_names == tuple(shell.joint_names)
    assert j.t.shape == (len(joints.points),) and s.t.shape == (len(shell.points),)
    for k in (0, len(joints.points) // 2, len(joints.points) - 1):
        pt = joints.points[k]
        assert j.t[k] == pt.time_from_start.sec + pt.time_from_start.nanosec * 1e-9
        np.testing.assert_array_equal(j.positions[k], pt.positions)
        np.testing.assert_array_equal(j.velocities[k], pt.velocities)
        np.testing.assert_array_equal(j.accelerations[k], pt.accelerations)
        np.testing.assert_array_equal(j.effort[k], pt.effort)
        tf = shell.points[k].transforms[0]
        np.testing.assert_array_equal(s.transforms[k, 0], [
            tf.translation.x, tf.translation.y, tf.translation.z,
            tf.rotation.x, tf.rotation.y, tf.rotation.z, tf.rotation.w])


def test_the_rebuilt_reference_equals_the_one_from_message_objects(messages):
    joints, shell = messages
    fast, start_fast = arrays_to_trajectory(decode_joint_trajectory(serialize_message(joints)),
                                            decode_shell_trajectory(serialize_message(shell)))
    slow, start_slow = messages_to_trajectory(joints, shell)
    assert start_fast == start_slow == START_NS
    for t in np.linspace(0.0, slow.duration, 17):
        a, b = fast.sample(t), slow.sample(t)
        np.testing.assert_array_equal(a.position, b.position)
        np.testing.assert_array_equal(a.q, b.q)
        np.testing.assert_array_equal(a.omega_dot, b.omega_dot)


@pytest.mark.parametrize('cut', [0, 7, -9])
def test_truncated_bytes_are_refused_with_a_clear_error(messages, cut):
    data = serialize_message(messages[0])
    bad = data[:cut] if cut > 0 else data[:len(data) + cut] if cut else b''
    with pytest.raises(InvalidInputError):
        decode_joint_trajectory(bad)
