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

"""Trajectory <-> trajectory messages: sampling, rolling kinematics, exact round trips."""

import numpy as np
import pytest
from rclpy.serialization import deserialize_message, serialize_message

from ros_sphere_robot.adapters.paths import path_to_poses, stamp_to_ns
from ros_sphere_robot.adapters.trajectory import (JOINT_NAMES, messages_to_trajectory,
                                                  path_marker, sample_times,
                                                  trajectory_to_joint_trajectory,
                                                  trajectory_to_path,
                                                  trajectory_to_shell_trajectory)
from ros_sphere_robot.core.errors import InvalidInputError
from ros_sphere_robot.core.model import SphereParams, SphereState
from ros_sphere_robot.core.reference import plan_polyline

from trajectory_msgs.msg import JointTrajectory, MultiDOFJointTrajectory

R = SphereParams().shell_radius
START_NS = 1_700_000_000_123_456_789


@pytest.fixture(scope='module')
def plan():
    # Two segments, headings 0 and 45 deg (feasible for the gimbal from the identity pose).
    return plan_polyline(SphereState(), np.array([[0.5, 0.0], [0.9, 0.4]]), SphereParams())


@pytest.fixture(scope='module')
def messages(plan):
    samples = plan.sample_rate(200.0)
    return (samples, trajectory_to_joint_trajectory(samples, START_NS),
            trajectory_to_shell_trajectory(samples, START_NS, R))


def test_sample_times_cover_the_duration_at_the_rate():
    ts = sample_times(1.0, 200.0)
    assert len(ts) == 201 and ts[0] == 0.0 and ts[-1] == 1.0
    np.testing.assert_allclose(np.diff(ts), 0.005, rtol=1e-9)
    ts = sample_times(1.0012, 200.0)
    assert ts[-1] == 1.0012 and ts[-2] == 1.0, 'the rest at the exact end is always sampled'
    assert list(sample_times(0.0, 200.0)) == [0.0]
    with pytest.raises(InvalidInputError):
        sample_times(1.0, 0.0)


def test_joint_trajectory_layout(messages):
    samples, joints, _ = messages
    assert list(joints.joint_names) == list(JOINT_NAMES)
    assert stamp_to_ns(joints.header.stamp) == START_NS, 'stamp = start time of the plan'
    assert joints.header.frame_id == 'odom'
    p = joints.points[100]
    np.testing.assert_array_equal(p.positions, samples.q[100])
    np.testing.assert_array_equal(p.velocities, samples.q_dot[100])
    np.testing.assert_array_equal(p.accelerations, samples.q_ddot[100])
    np.testing.assert_array_equal(p.effort, samples.tau_ff[100])
    assert p.time_from_start.sec + p.time_from_start.nanosec * 1e-9 == pytest.approx(0.5)


def test_shell_twist_is_the_rolling_velocity_in_floor_axes(messages, plan):
    samples, _, shell = messages
    k = int(np.argmax(np.linalg.norm(samples.omega, axis=1)))
    p = shell.points[k]
    tf, vel = p.transforms[0], p.velocities[0]
    assert tf.translation.z == R, 'the centre rides at height R'
    np.testing.assert_allclose([vel.angular.x, vel.angular.y, vel.angular.z], samples.omega[k])
    # Rolling without slip: v = omega x (R e_z); check against a finite difference of the
    # sampled positions (floor axes), not only against the formula.
    dt = 1e-4
    t = samples.t[k]
    fd = (plan.sample(t + dt).position - plan.sample(t - dt).position) / (2 * dt)
    np.testing.assert_allclose([vel.linear.x, vel.linear.y], fd, atol=1e-6,
                               err_msg='shell linear velocity must be d(centre)/dt')
    assert vel.linear.z == 0.0
    assert np.linalg.norm(fd) > 0.1, 'the sample chosen must be a moving one'


def test_round_trip_through_cdr_rebuilds_the_reference(messages, plan):
    samples, joints, shell = messages
    joints = deserialize_message(serialize_message(joints), JointTrajectory)
    shell = deserialize_message(serialize_message(shell), MultiDOFJointTrajectory)
    traj, start_ns = messages_to_trajectory(joints, shell)
    assert start_ns == START_NS
    assert traj.duration == pytest.approx(plan.duration, abs=1e-9)
    back = traj.sample_many(samples.t)
    dots = np.abs(np.einsum('ij,ij->i', back.quaternion, samples.quaternion))
    np.testing.assert_allclose(dots, 1.0, atol=1e-12,
                               err_msg='orientations must survive (q and -q are one rotation)')
    for name in ('position', 'omega', 'omega_dot', 'q', 'q_dot', 'q_ddot', 'tau_ff'):
        np.testing.assert_allclose(getattr(back, name), getattr(samples, name), atol=1e-12,
                                   err_msg=f'{name} must survive the message round trip')
    # Between samples the interpolation must follow the analytic plan closely.
    mid = samples.t[:-1] + 0.0025
    exact, interp = plan.sample_many(mid), traj.sample_many(mid)
    assert np.abs(interp.position - exact.position).max() < 1e-6
    assert np.abs(interp.q - exact.q).max() < 1e-4


def test_mismatched_messages_are_refused(messages):
    samples, joints, shell = messages
    other = trajectory_to_shell_trajectory(samples, START_NS + 1, R)
    with pytest.raises(InvalidInputError, match='stamps'):
        messages_to_trajectory(joints, other)
    short = trajectory_to_joint_trajectory(samples, START_NS)
    short.points = short.points[:-1]
    with pytest.raises(InvalidInputError, match='points'):
        messages_to_trajectory(short, shell)
    renamed = trajectory_to_joint_trajectory(samples, START_NS)
    renamed.joint_names = ['a', 'b']
    with pytest.raises(InvalidInputError, match='pendulum_q1'):
        messages_to_trajectory(renamed, shell)
    bad = trajectory_to_joint_trajectory(samples, START_NS)
    bad.points[3].positions = [float('nan'), 0.0]
    with pytest.raises(InvalidInputError, match='NaN'):
        messages_to_trajectory(bad, shell)


def test_joint_order_in_the_message_does_not_matter(messages):
    samples, joints, shell = messages
    swapped = trajectory_to_joint_trajectory(samples, START_NS)
    swapped.joint_names = list(reversed(JOINT_NAMES))
    for p in swapped.points:
        for attr in ('positions', 'velocities', 'accelerations', 'effort'):
            setattr(p, attr, list(reversed(getattr(p, attr))))
    traj, _ = messages_to_trajectory(swapped, shell)
    np.testing.assert_allclose(traj.sample_many(samples.t).q, samples.q, atol=1e-12)


def test_planned_path_and_marker(plan):
    coarse = plan.sample_rate(20.0)
    path = trajectory_to_path(coarse, START_NS, R)
    poses = path_to_poses(path)
    np.testing.assert_allclose(poses.xy[-1], [0.9, 0.4], atol=1e-9)
    assert np.all(poses.positions[:, 2] == R), 'planned_path is the centre path at height R'
    markers = path_marker(coarse.position, START_NS)
    m = markers.markers[0]
    assert m.type == m.LINE_STRIP and m.ns == 'planned_path' and len(m.points) == len(coarse)
