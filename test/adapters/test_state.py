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

"""State, torque, marker and diagnostics adapters: conventions, round trips, bad input."""

import math

from diagnostic_msgs.msg import DiagnosticStatus
import numpy as np
import pytest

from ros_sphere_robot.adapters.diagnostics import (array_to_msg, ERROR, OK, status_to_msg,
                                                   values_from_status)
from ros_sphere_robot.adapters.markers import markers_from_state
from ros_sphere_robot.adapters.paths import ns_to_stamp
from ros_sphere_robot.adapters.state import (effort_from_msg, effort_to_msg, JOINT_NAMES,
                                             joint_state_from_state, odometry_from_state,
                                             state_from_messages)
from ros_sphere_robot.core.errors import InvalidInputError
from ros_sphere_robot.core.kinematics import quat_from_rotvec, quat_to_matrix
from ros_sphere_robot.core.model import SphereParams, SphereState
from ros_sphere_robot.core.perturbations import MeasurementNoise

from sensor_msgs.msg import JointState
from std_msgs.msg import Float64MultiArray

R = 0.1


def _random_state(rng):
    quat = quat_from_rotvec(rng.normal(0.0, 1.0, 3))
    return SphereState(position=rng.uniform(-5, 5, 2), quaternion=quat,
                       omega=rng.normal(0.0, 3.0, 3), q=rng.uniform(-1.0, 1.0, 2),
                       q_dot=rng.normal(0.0, 2.0, 2))


def _twist(odom):
    t = odom.twist.twist
    return (np.array([t.linear.x, t.linear.y, t.linear.z]),
            np.array([t.angular.x, t.angular.y, t.angular.z]))


def test_round_trip_recovers_the_state():
    rng = np.random.default_rng(1)
    stamp = ns_to_stamp(1_234_567_890_123)
    for _ in range(50):
        s = _random_state(rng)
        odom = odometry_from_state(s, stamp, R)
        joints = joint_state_from_state(s, [0.1, -0.2], stamp)
        back = state_from_messages(odom, joints)
        np.testing.assert_allclose(back.to_array(), s.to_array(), atol=1e-12,
                                   err_msg='Odometry + JointState must carry the full state')
    assert odom.pose.pose.position.z == R, 'the shell centre sits one radius above the floor'
    assert (odom.header.frame_id, odom.child_frame_id) == ('odom', 'base_link')
    assert list(joints.name) == list(JOINT_NAMES) and list(joints.effort) == [0.1, -0.2]


def test_twist_is_in_the_child_frame_and_obeys_rolling_without_slip():
    # Rolling about the floor y axis at w rad/s moves the centre along +x at R w (REP 103).
    w = 2.0
    upright = SphereState(omega=[0.0, w, 0.0])
    lin, ang = _twist(odometry_from_state(upright, ns_to_stamp(0), R))
    np.testing.assert_allclose(lin, [R * w, 0.0, 0.0], atol=1e-15)
    np.testing.assert_allclose(ang, [0.0, w, 0.0], atol=1e-15)
    # The same motion with the shell rotated: the twist components are in the shell frame,
    # so rotating them by the pose orientation gives back the floor-frame velocities.
    quat = quat_from_rotvec([0.3, -1.1, 0.7])
    tilted = SphereState(quaternion=quat, omega=[0.5, w, -0.4])
    lin, ang = _twist(odometry_from_state(tilted, ns_to_stamp(0), R))
    rot = quat_to_matrix(quat)
    np.testing.assert_allclose(rot @ lin, [R * w, -R * 0.5, 0.0], atol=1e-14,
                               err_msg='v_centre = omega x (R e_z) in floor axes')
    np.testing.assert_allclose(rot @ ang, [0.5, w, -0.4], atol=1e-14)
    assert not np.allclose(lin, rot @ lin), 'a rotated shell must change the body components'


def test_joint_order_does_not_matter_and_missing_joints_are_refused():
    s = SphereState(q=[0.2, -0.3], q_dot=[1.0, 2.0])
    odom = odometry_from_state(s, ns_to_stamp(0), R)
    swapped = JointState(name=['pendulum_q2', 'pendulum_q1'], position=[-0.3, 0.2],
                         velocity=[2.0, 1.0])
    np.testing.assert_allclose(state_from_messages(odom, swapped).q, [0.2, -0.3])
    with pytest.raises(InvalidInputError, match='pendulum_q1'):
        state_from_messages(odom, JointState(name=['pendulum_q2'], position=[0.0],
                                             velocity=[0.0]))
    with pytest.raises(InvalidInputError, match='velocity'):
        state_from_messages(odom, JointState(name=list(JOINT_NAMES), position=[0.0, 0.0]))
    bad = odometry_from_state(s, ns_to_stamp(0), R)
    bad.twist.twist.angular.x = math.nan
    with pytest.raises(InvalidInputError):
        state_from_messages(bad, swapped)
    bad.twist.twist.angular.x = 0.0
    bad.pose.pose.orientation.w = 0.0
    with pytest.raises(InvalidInputError, match='quaternion'):
        state_from_messages(bad, swapped)


def test_covariance_matches_the_noise_it_describes():
    rng = np.random.default_rng(7)
    s = SphereState(quaternion=quat_from_rotvec([0.4, 0.9, -0.2]), omega=[1.0, -2.0, 0.5])
    noise = MeasurementNoise(position=0.01, orientation=0.02, omega=0.3)
    odom = odometry_from_state(s, ns_to_stamp(0), R, noise=noise)
    pose_cov = np.array(odom.pose.covariance).reshape(6, 6)
    np.testing.assert_allclose(np.diag(pose_cov), [1e-4, 1e-4, 0.0, 4e-4, 4e-4, 4e-4])
    cov = np.array(odom.twist.covariance).reshape(6, 6)
    # Monte Carlo: twists computed from omega + N(0, 0.3^2 I) (orientation exact).
    samples = np.array([np.concatenate(_twist(odometry_from_state(
        SphereState(quaternion=s.quaternion, omega=s.omega + rng.normal(0.0, 0.3, 3)),
        ns_to_stamp(0), R))) for _ in range(4000)])
    empirical = np.cov(samples.T)
    assert np.max(np.abs(empirical - cov)) < 0.1 * np.max(np.abs(cov)), (
        f'twist covariance must be s_w^2 M M^T:\nformula\n{cov}\nempirical\n{empirical}')
    exact = odometry_from_state(s, ns_to_stamp(0), R)
    assert not any(exact.pose.covariance) and not any(exact.twist.covariance), (
        'an exact simulation publishes zero covariance')


def test_effort_round_trip_and_refusals():
    msg = effort_to_msg([0.25, -1.5])
    assert list(msg.data) == [0.25, -1.5] and msg.layout.dim[0].size == 2
    np.testing.assert_array_equal(effort_from_msg(msg), [0.25, -1.5])
    for data, match in (([1.0], '2 torques'), ([1.0, 2.0, 3.0], '2 torques'),
                        ([math.nan, 0.0], 'non-finite'), ([0.0, math.inf], 'non-finite')):
        with pytest.raises(InvalidInputError, match=match):
            effort_from_msg(Float64MultiArray(data=data))
    with pytest.raises(InvalidInputError):
        effort_to_msg([math.nan, 0.0])


def test_markers_put_the_pendulum_below_the_centre_at_rest():
    params = SphereParams()
    rest = SphereState.at_rest(1.0, -2.0, quat_from_rotvec([0.0, 0.0, 0.8]))
    shell, stripe, rod, bob = markers_from_state(rest, params, ns_to_stamp(0)).markers
    centre = np.array([1.0, -2.0, params.shell_radius])
    assert shell.scale.x == pytest.approx(2 * params.shell_radius)
    np.testing.assert_allclose([shell.pose.position.x, shell.pose.position.y,
                                shell.pose.position.z], centre)
    com = np.array([bob.pose.position.x, bob.pose.position.y, bob.pose.position.z])
    np.testing.assert_allclose(com, centre - [0.0, 0.0, params.pendulum_com], atol=1e-12,
                               err_msg='a hanging pendulum has its COM l_c straight below')
    tip = stripe.points[1]
    assert math.dist((tip.x, tip.y, tip.z), centre) == pytest.approx(params.shell_radius)
    assert len(rod.points) == 2


def test_diagnostic_status_shape():
    st = status_to_msg('/r1/plant_sim: plant', ERROR, 'state stale', {'rate_hz': 199.87654321,
                                                                      'ok': True, 'n': 3})
    assert st.level == DiagnosticStatus.ERROR
    assert values_from_status(st) == {'rate_hz': '199.877', 'ok': 'true', 'n': '3'}
    arr = array_to_msg(ns_to_stamp(5), [st, status_to_msg('x', OK, '', {})])
    assert arr.header.stamp.nanosec == 5 and len(arr.status) == 2
    with pytest.raises(ValueError):
        status_to_msg('x', 7, '', {})
