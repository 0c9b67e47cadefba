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

"""MarkersEncoder: the template-patched CDR is what rclpy makes of markers_from_state."""

from hypothesis import given, settings
from hypothesis import strategies as st
import numpy as np
import pytest
from rclpy.serialization import deserialize_message, serialize_message

from ros_sphere_robot.adapters.marker_wire import MarkersEncoder
from ros_sphere_robot.adapters.markers import marker_points, markers_from_state
from ros_sphere_robot.adapters.paths import ns_to_stamp
from ros_sphere_robot.core.kinematics import pendulum_axis, quat_to_matrix
from ros_sphere_robot.core.model import SphereParams, SphereState

from visualization_msgs.msg import MarkerArray

finite = st.floats(-50.0, 50.0, allow_nan=False)
angle = st.floats(-3.0, 3.0, allow_nan=False)
quaternion = st.tuples(*[st.floats(-1.0, 1.0, allow_nan=False)] * 4).filter(
    lambda v: sum(c * c for c in v) > 1e-3)


def _state(position, quat, q):
    quat = np.array(quat) / np.linalg.norm(quat)
    return SphereState(position=np.array(position), quaternion=quat,
                       q=np.array(q), omega=np.zeros(3), q_dot=np.zeros(2))


def _as_messages(data: bytes) -> MarkerArray:
    # Compared as messages: CDR padding bytes are unspecified.
    return deserialize_message(data, MarkerArray)


@settings(max_examples=60, deadline=None)
@given(position=st.tuples(finite, finite), quat=quaternion, q=st.tuples(angle, angle),
       stamp_ns=st.integers(0, (2**31 - 1) * 10**9))
def test_encoded_markers_equal_rclpy_serialisation_of_markers_from_state(position, quat, q,
                                                                         stamp_ns):
    params = SphereParams()
    state = _state(position, quat, q)
    encoded = MarkersEncoder(params).encode(state.position, state.quaternion, state.q,
                                            stamp_ns)
    reference = serialize_message(markers_from_state(state, params, ns_to_stamp(stamp_ns)))
    assert len(encoded) == len(reference)
    assert _as_messages(encoded) == _as_messages(reference)


@pytest.mark.parametrize('frame_id, radius, com', [('odom', 0.1, 0.05), ('map', 0.25, 0.2),
                                                   ('a_much_longer_floor_frame', 0.1, 0.01)])
def test_other_robots_and_frames(frame_id, radius, com):
    params = SphereParams(shell_radius=radius, pendulum_com=com)
    encoder = MarkersEncoder(params, frame_id, lifetime_s=1.25)
    state = _state((0.4, -1.2), (0.1, 0.2, 0.3, 0.9), (0.3, -0.2))
    got = _as_messages(encoder.encode(state.position, state.quaternion, state.q, 7_000_000_123))
    want = _as_messages(serialize_message(markers_from_state(
        state, params, ns_to_stamp(7_000_000_123), frame_id, lifetime_s=1.25)))
    assert got == want
    assert got.markers[0].header.frame_id == frame_id
    assert (got.markers[0].header.stamp.sec, got.markers[0].header.stamp.nanosec) == (7, 123)


def test_one_encoder_encodes_many_states_independently():
    params = SphereParams()
    encoder = MarkersEncoder(params)
    a = _state((1.0, 2.0), (0.0, 0.0, 0.0, 1.0), (0.0, 0.0))
    b = _state((-3.0, 0.5), (0.3, -0.1, 0.2, 0.9), (0.5, 0.4))
    first = encoder.encode(a.position, a.quaternion, a.q, 1)
    encoder.encode(b.position, b.quaternion, b.q, 2)
    assert _as_messages(encoder.encode(a.position, a.quaternion, a.q, 1)) == _as_messages(first)


@settings(max_examples=60, deadline=None)
@given(position=st.tuples(finite, finite), quat=quaternion, q=st.tuples(angle, angle))
def test_marker_points_match_the_kinematics(position, quat, q):
    params = SphereParams()
    state = _state(position, quat, q)
    centre, tip, com = marker_points(state.position, state.quaternion, state.q, params)
    c = np.array([state.position[0], state.position[1], params.shell_radius])
    np.testing.assert_allclose(centre, c, atol=1e-12)
    np.testing.assert_allclose(
        tip, c + params.shell_radius * quat_to_matrix(state.quaternion)[:, 0], atol=1e-12)
    np.testing.assert_allclose(
        com, c + params.pendulum_com * pendulum_axis(state.quaternion, state.q), atol=1e-12)
