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
adapters.markers: the RViz MarkerArray of the robot (shell, stripe, pendulum rod and COM).

Checks the table of the module docstring (ids, types, namespace, action), the headers and
identity poses, the lifetime's split into seconds and nanoseconds, colours and radius-relative
scales, and the points of ``marker_points`` at hand-computed configurations (shell rotations,
gimbal angles, non-unit quaternions, other robots). The CDR encoder's agreement and the
cross-check against ``core.kinematics`` for random states are in ``test_marker_wire.py``.
"""

import math

import numpy as np
import pytest

from ros_sphere_robot.adapters import markers
from ros_sphere_robot.adapters.markers import MARKER_NAMESPACE, marker_points, markers_from_state
from ros_sphere_robot.adapters.paths import ns_to_stamp
from ros_sphere_robot.core.errors import InvalidInputError
from ros_sphere_robot.core.model import SphereParams, SphereState

from visualization_msgs.msg import Marker, MarkerArray

S = math.sqrt(0.5)
IDENTITY = (0.0, 0.0, 0.0, 1.0)
YAW_90 = (0.0, 0.0, S, S)        # +90 deg about the floor z axis (x, y, z, w)
PITCH_90 = (0.0, S, 0.0, S)      # +90 deg about y: the shell has rolled a quarter turn along +x
ROLL_180 = (1.0, 0.0, 0.0, 0.0)  # half turn about x: the shell is upside down


def _state(position=(0.0, 0.0), quaternion=IDENTITY, q=(0.0, 0.0), omega=(0.0, 0.0, 0.0),
           q_dot=(0.0, 0.0)):
    return SphereState(position=np.array(position, dtype=float),
                       quaternion=np.array(quaternion, dtype=float), q=np.array(q, dtype=float),
                       omega=np.array(omega, dtype=float), q_dot=np.array(q_dot, dtype=float))


def _xyz(point):
    return np.array([point.x, point.y, point.z])


def _build(state=None, params=None, **kwargs):
    state = _state((0.3, -1.2), YAW_90, (0.2, -0.1)) if state is None else state
    params = SphereParams() if params is None else params
    return markers_from_state(state, params, ns_to_stamp(12_000_000_345), **kwargs)


def test_public_names():
    assert set(markers.__all__) == {'MARKER_NAMESPACE', 'marker_points', 'markers_from_state'}
    assert MARKER_NAMESPACE == 'sphere_robot'


def test_four_markers_with_the_documented_ids_types_and_namespace():
    out = _build()
    assert isinstance(out, MarkerArray)
    assert [m.id for m in out.markers] == [0, 1, 2, 3]
    assert [m.type for m in out.markers] == [Marker.SPHERE, Marker.ARROW, Marker.LINE_LIST,
                                             Marker.SPHERE]
    # ADD with fixed (ns, id) pairs: every publication replaces the previous markers in RViz
    # instead of piling new ones up.
    assert all(m.action == Marker.ADD for m in out.markers)
    assert all(m.ns == MARKER_NAMESPACE for m in out.markers)
    assert len({(m.ns, m.id) for m in out.markers}) == 4
    shell, stripe, rod, bob = out.markers
    assert len(stripe.points) == 2 and len(rod.points) == 2, 'one arrow, one line segment'
    assert len(shell.points) == 0 and len(bob.points) == 0, 'spheres are placed by their pose'


@pytest.mark.parametrize('frame_id', [None, 'map', 'robot_2/odom'])
def test_every_marker_carries_the_stamp_and_the_floor_frame(frame_id):
    kwargs = {} if frame_id is None else {'frame_id': frame_id}
    out = _build(**kwargs)
    for m in out.markers:
        assert m.header.frame_id == (frame_id or 'odom'), 'the floor frame, odom by default'
        assert (m.header.stamp.sec, m.header.stamp.nanosec) == (12, 345)


def test_poses_are_identity_so_points_are_floor_coordinates():
    shell, stripe, rod, bob = _build().markers
    for m in (shell, stripe, rod, bob):
        o = m.pose.orientation
        assert (o.x, o.y, o.z, o.w) == (0.0, 0.0, 0.0, 1.0), f'marker {m.id}'
    # The arrow and the line list are drawn from their points in the marker's pose: with the
    # pose at the origin the points are floor-frame coordinates.
    for m in (stripe, rod):
        assert (m.pose.position.x, m.pose.position.y, m.pose.position.z) == (0.0, 0.0, 0.0)


@pytest.mark.parametrize('lifetime_s, sec, nanosec', [
    (0.0, 0, 0),                  # 0: forever
    (0.1, 0, 100_000_000),        # 0.1 * 1e9 is not exact in binary: rounded, not truncated
    (0.5, 0, 500_000_000),
    (1.25, 1, 250_000_000),
    (2.0, 2, 0),
    (3.000000001, 3, 1),
    (7.75, 7, 750_000_000),
    (0.9999999999, 1, 0),         # rounds up to a whole second: nanosec stays below 1e9
])
def test_lifetime_is_split_into_seconds_and_nanoseconds(lifetime_s, sec, nanosec):
    out = _build(lifetime_s=lifetime_s)
    for m in out.markers:
        assert (m.lifetime.sec, m.lifetime.nanosec) == (sec, nanosec), f'marker {m.id}'


@pytest.mark.parametrize('lifetime_s', [-0.5, math.inf, math.nan])
def test_a_negative_or_non_finite_lifetime_is_refused(lifetime_s):
    with pytest.raises(InvalidInputError, match='a duration must be finite and >= 0 s'):
        _build(lifetime_s=lifetime_s)


def test_default_lifetime_is_half_a_second():
    for m in _build().markers:
        assert (m.lifetime.sec, m.lifetime.nanosec) == (0, 500_000_000)


def test_colours_shell_translucent_the_rest_opaque_and_distinct():
    shell, stripe, rod, bob = _build().markers
    for m in (shell, stripe, rod, bob):
        rgba = (m.color.r, m.color.g, m.color.b, m.color.a)
        assert all(0.0 <= c <= 1.0 for c in rgba), f'marker {m.id}: {rgba}'
    assert 0.0 < shell.color.a < 1.0, 'the shell is translucent: the pendulum shows through'
    assert stripe.color.a == rod.color.a == bob.color.a == 1.0
    rgb = {(m.color.r, m.color.g, m.color.b) for m in (stripe, rod, bob)}
    assert len(rgb) == 3, 'stripe, rod and COM have different colours'


def _scales(radius):
    params = SphereParams(shell_radius=radius, pendulum_com=0.4 * radius)
    return [(m.scale.x, m.scale.y, m.scale.z) for m in _build(params=params).markers]


def test_scales_follow_the_shell_radius():
    shell, stripe, rod, bob = _scales(0.1)
    assert shell == pytest.approx((0.2, 0.2, 0.2)), 'a sphere of diameter 2 R'
    assert bob[0] == bob[1] == bob[2], 'the COM is a round sphere'
    assert 0.0 < bob[0] < shell[0]
    shaft, head_diameter, head_length = stripe
    assert 0.0 < shaft < head_diameter, 'the arrow head is wider than its shaft'
    assert 0.0 < head_length < 0.1, 'the head is shorter than the arrow (length R)'
    assert 0.0 < rod[0] < 0.1, 'the rod is a thin line'
    # Everything is drawn in proportion to R: a robot 10 x larger looks the same, 10 x larger.
    for radius in (0.25, 1.0):
        np.testing.assert_allclose(np.array(_scales(radius)) / radius,
                                   np.array(_scales(0.1)) / 0.1, rtol=1e-12)


#: (quaternion, q, stripe tip offset in units of R, COM offset in units of l_c), floor frame.
CONFIGURATIONS = {
    'upright': (IDENTITY, (0.0, 0.0), (1.0, 0.0, 0.0), (0.0, 0.0, -1.0)),
    'yawed_90': (YAW_90, (0.0, 0.0), (0.0, 1.0, 0.0), (0.0, 0.0, -1.0)),
    # After a quarter roll along +x the stripe points down to the contact point and the body
    # z axis (the pendulum's axis at q = 0, pointing down) lies along -x.
    'rolled_90': (PITCH_90, (0.0, 0.0), (0.0, 0.0, -1.0), (-1.0, 0.0, 0.0)),
    'upside_down': (ROLL_180, (0.0, 0.0), (1.0, 0.0, 0.0), (0.0, 0.0, 1.0)),
    # d(q) = (-sin q1 cos q2, sin q2, -cos q1 cos q2) in shell axes
    'q1_90': (IDENTITY, (0.5 * math.pi, 0.0), (1.0, 0.0, 0.0), (-1.0, 0.0, 0.0)),
    'q2_90': (IDENTITY, (0.0, 0.5 * math.pi), (1.0, 0.0, 0.0), (0.0, 1.0, 0.0)),
    'q1_180': (IDENTITY, (math.pi, 0.0), (1.0, 0.0, 0.0), (0.0, 0.0, 1.0)),
    'yawed_q1_90': (YAW_90, (0.5 * math.pi, 0.0), (0.0, 1.0, 0.0), (0.0, -1.0, 0.0)),
}


@pytest.mark.parametrize('name', list(CONFIGURATIONS))
def test_marker_points_at_hand_computed_configurations(name):
    quat, q, tip_dir, com_dir = CONFIGURATIONS[name]
    params = SphereParams()
    r, lc = params.shell_radius, params.pendulum_com
    centre, tip, com = marker_points((0.3, -1.2), quat, q, params)
    c = np.array([0.3, -1.2, r])
    np.testing.assert_allclose(centre, c, atol=1e-15)
    np.testing.assert_allclose(tip, c + r * np.array(tip_dir), atol=1e-12)
    np.testing.assert_allclose(com, c + lc * np.array(com_dir), atol=1e-12)


def test_rolled_stripe_touches_the_floor_at_the_contact_point():
    _, tip, _ = marker_points((2.0, 1.0), PITCH_90, (0.0, 0.0), SphereParams())
    np.testing.assert_allclose(tip, (2.0, 1.0, 0.0), atol=1e-12)


def test_marker_points_accepts_sequences_and_returns_float_triples():
    out = marker_points([1, 2], [0, 0, 0, 1], [0, 0], SphereParams())
    assert isinstance(out, tuple) and len(out) == 3
    for point in out:
        assert isinstance(point, tuple) and len(point) == 3
        assert all(type(v) is float for v in point)
    assert out[0] == (1.0, 2.0, SphereParams().shell_radius)


@pytest.mark.parametrize('scale', [1e-3, 0.5, 2.0, 1e3])
def test_marker_points_normalise_the_quaternion(scale):
    quat = np.array([0.1, -0.3, 0.2, 0.9])
    unit = marker_points((0.1, 0.2), quat / np.linalg.norm(quat), (0.4, -0.2), SphereParams())
    scaled = marker_points((0.1, 0.2), scale * quat, (0.4, -0.2), SphereParams())
    np.testing.assert_allclose(scaled, unit, atol=1e-12)


@pytest.mark.parametrize('radius, com', [(0.25, 0.2), (2.0, 0.5), (0.01, 0.009)])
def test_marker_points_use_the_robots_radius_and_pendulum_length(radius, com):
    params = SphereParams(shell_radius=radius, pendulum_com=com)
    quat = np.array([0.3, -0.2, 0.5, 0.78])
    centre, tip, bob = marker_points((-0.7, 0.4), quat / np.linalg.norm(quat), (0.6, 0.3),
                                     params)
    assert centre[2] == radius, 'the centre is R above the floor'
    assert math.dist(centre, tip) == pytest.approx(radius, rel=1e-12)
    assert math.dist(centre, bob) == pytest.approx(com, rel=1e-12)


def test_markers_are_placed_at_marker_points():
    params = SphereParams()
    state = _state((-0.4, 2.5), (0.2, 0.1, -0.3, 0.9), (0.35, -0.25))
    centre, tip, com = marker_points(state.position, state.quaternion, state.q, params)
    shell, stripe, rod, bob = markers_from_state(state, params, ns_to_stamp(0)).markers
    np.testing.assert_array_equal(_xyz(shell.pose.position), centre)
    np.testing.assert_array_equal([_xyz(p) for p in stripe.points], [centre, tip])
    np.testing.assert_array_equal([_xyz(p) for p in rod.points], [centre, com])
    np.testing.assert_array_equal(_xyz(bob.pose.position), com)


def test_markers_depend_on_the_pose_only_not_on_the_velocities():
    pose = {'position': (1.0, -1.0), 'quaternion': (0.1, 0.2, 0.3, 0.9), 'q': (0.3, 0.1)}
    still = _build(_state(**pose))
    moving = _build(_state(**pose, omega=(3.0, -2.0, 1.0), q_dot=(5.0, -4.0)))
    assert still == moving


def test_each_call_builds_new_independent_messages():
    a = _build(_state((0.0, 0.0)))
    kept = [_xyz(p) for p in a.markers[1].points]
    b = _build(_state((5.0, 5.0)))
    assert b.markers[0].pose.position.x == 5.0
    np.testing.assert_array_equal([_xyz(p) for p in a.markers[1].points], kept)
    # the arrow and the rod start at the centre, but not as one shared Point object
    shell, stripe, rod, _ = a.markers
    stripe.points[0].x = 99.0
    assert rod.points[0].x == 0.0 and shell.pose.position.x == 0.0
