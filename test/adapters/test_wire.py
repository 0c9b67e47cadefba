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
adapters.wire: the raw-CDR fast path against rclpy's messages and a second, independent codec.

The references are the message objects of :mod:`ros_sphere_robot.adapters.state` serialised
by ``rclpy.serialization`` and the generic CDR codec of ``rosbags``. Serialized bytes are never
compared: rmw leaves arbitrary values in CDR padding, so two correct encodings of one message
may differ there. Messages are compared after decoding instead.
"""

import math
import struct

from hypothesis import given, HealthCheck, settings
from hypothesis import strategies as st
from nav_msgs.msg import Odometry
import numpy as np
import pytest
from rclpy.serialization import deserialize_message, serialize_message

from ros_sphere_robot.adapters.paths import ns_to_stamp
from ros_sphere_robot.adapters.state import (EFFORT_LABEL, effort_to_msg, JOINT_NAMES,
                                             joint_state_from_state, odometry_from_state,
                                             pose_covariance, state_from_messages,
                                             twist_covariance)
from ros_sphere_robot.adapters.wire import (decode_effort, decode_joint_state,
                                            decode_odometry, decode_stamp_ns, encode_effort,
                                            JointStateEncoder, OdometryEncoder, state_array)
from ros_sphere_robot.core.errors import InvalidInputError
from ros_sphere_robot.core.model import SphereState
from ros_sphere_robot.core.perturbations import MeasurementNoise

from rosbags.typesys import get_typestore, Stores
from sensor_msgs.msg import JointState
from std_msgs.msg import Float64MultiArray, MultiArrayDimension

NS = 1_000_000_000
MAX_STAMP_NS = (2 ** 31 - 1) * NS + NS - 1      # the last instant an int32 ``sec`` holds
TYPESTORE = get_typestore(Stores.ROS2_JAZZY)
ODOM, JOINTS, EFFORT = ('nav_msgs/msg/Odometry', 'sensor_msgs/msg/JointState',
                        'std_msgs/msg/Float64MultiArray')
# Multi-byte UTF-8 characters make a string's byte length differ from its length in
# characters, which is what the CDR alignment after it depends on.
ALPHABET = 'abcdefghijklmnopqrstuvwxyz_/0123456789\u00e9\u00df\u03c9'
DERANDOMIZED = settings(derandomize=True, deadline=None, max_examples=300,
                        suppress_health_check=[HealthCheck.too_slow])


# -- random inputs (seeded) -------------------------------------------------------------------
def _unit_quaternion(rng):
    """
    Return a random unit quaternion that ``SphereState`` stores bit for bit as given.

    ``SphereState`` divides the quaternion by its norm, which in floating point moves about a
    third of unit quaternions by an ulp (and may cycle); the encoder writes ``x[2:6]`` as
    given, so "pose exactly equal" needs a fixed point of that normalisation: draw until one.
    """
    while True:
        quat = rng.normal(size=4)
        quat /= np.linalg.norm(quat)
        if np.array_equal(SphereState(quaternion=quat).quaternion, quat):
            return quat


def _random_x(rng):
    return np.concatenate([rng.uniform(-1e3, 1e3, 2), _unit_quaternion(rng),
                           rng.normal(0.0, 5.0, 3), rng.uniform(-1.5, 1.5, 2),
                           rng.normal(0.0, 5.0, 2)])


def _random_stamp_ns(rng):
    kind = rng.integers(4)
    if kind == 0:
        return int(rng.choice([0, 1, NS - 1, NS, MAX_STAMP_NS]))
    if kind == 1:
        return int(rng.integers(0, NS))                         # nanoseconds only
    if kind == 2:
        return int(rng.integers(2 ** 31 - 100, 2 ** 31)) * NS + int(rng.integers(0, NS))
    return int(rng.integers(0, 2 ** 31)) * NS + int(rng.integers(0, NS))


def _random_name(rng, max_len=12):
    return ''.join(rng.choice(list(ALPHABET), size=int(rng.integers(0, max_len + 1))))


def _random_noise(rng):
    if rng.random() < 0.3:
        return None
    return MeasurementNoise(position=float(rng.uniform(0.0, 0.1)),
                            orientation=float(rng.uniform(0.0, 0.1)),
                            omega=float(rng.choice([0.0, rng.uniform(0.0, 2.0)])))


def _xyz(v):
    return [v.x, v.y, v.z]


def _twist6(msg):
    return np.array(_xyz(msg.twist.twist.linear) + _xyz(msg.twist.twist.angular))


def _pose7(msg):
    p = msg.pose.pose
    return _xyz(p.position) + [p.orientation.x, p.orientation.y, p.orientation.z,
                               p.orientation.w]


def _stamp_ns(header):
    return header.stamp.sec * NS + header.stamp.nanosec


def _random_odometry(rng, quat_norm=None):
    """Return an rclpy Odometry with every field random (quaternion unit or of ``quat_norm``)."""
    msg = Odometry()
    msg.header.stamp = ns_to_stamp(_random_stamp_ns(rng))
    msg.header.frame_id, msg.child_frame_id = _random_name(rng), _random_name(rng)
    quat = rng.normal(size=4)
    quat *= (quat_norm if quat_norm is not None else 1.0) / np.linalg.norm(quat)
    p = msg.pose.pose
    p.position.x, p.position.y, p.position.z = (float(v) for v in rng.normal(0.0, 100.0, 3))
    p.orientation.x, p.orientation.y, p.orientation.z, p.orientation.w = map(float, quat)
    t = msg.twist.twist
    t.linear.x, t.linear.y, t.linear.z = (float(v) for v in rng.normal(0.0, 3.0, 3))
    t.angular.x, t.angular.y, t.angular.z = (float(v) for v in rng.normal(0.0, 5.0, 3))
    msg.pose.covariance = rng.normal(size=36).tolist()
    msg.twist.covariance = rng.normal(size=36).tolist()
    return msg


def _random_joint_state(rng, names=None):
    """Return an rclpy JointState: random names unless given, arrays of independent lengths."""
    if names is None:
        names = [_random_name(rng) for _ in range(int(rng.integers(0, 6)))]
    msg = JointState(name=list(names))
    msg.header.stamp = ns_to_stamp(_random_stamp_ns(rng))
    msg.header.frame_id = _random_name(rng)
    for field in ('position', 'velocity', 'effort'):
        n = len(names) if rng.random() < 0.7 else int(rng.integers(0, 6))
        setattr(msg, field, rng.normal(0.0, 2.0, n).tolist())
    return msg


def _effort_msg(values, dims):
    msg = Float64MultiArray(data=[float(v) for v in values])
    msg.layout.dim = [MultiArrayDimension(label=label, size=size, stride=stride)
                      for label, size, stride in dims]
    return msg


# -- 1. encoders against adapters.state + rclpy ----------------------------------------------
def _random_encoder_inputs(rng):
    """Return a random state, stamp [ns], frame and child frame (0..12 characters each)."""
    return _random_x(rng), _random_stamp_ns(rng), _random_name(rng), _random_name(rng)


def test_odometry_encoder_matches_odometry_from_state():
    rng = np.random.default_rng(20260)
    for _ in range(300):
        x, stamp_ns, frame, child = _random_encoder_inputs(rng)
        radius = float(rng.uniform(0.02, 2.0))
        noise = _random_noise(rng)
        state = SphereState.from_array(x)
        want = odometry_from_state(state, ns_to_stamp(stamp_ns), radius, frame, child, noise)
        tw_cov = (twist_covariance(noise, x[2:6], radius)
                  if noise is not None and noise.omega > 0.0 else None)
        data = OdometryEncoder(radius, frame, child, pose_covariance(noise)).encode(
            x, stamp_ns, tw_cov)
        got = deserialize_message(data, Odometry)
        case = f'stamp {stamp_ns} ns, frames {frame!r}/{child!r}, x {x.tolist()}'
        assert got.header == want.header, f'header (stamp, frame id) must survive: {case}'
        assert got.child_frame_id == want.child_frame_id, f'child frame: {case}'
        assert _pose7(got) == _pose7(want), \
            f'the pose is copied from the state, so it must be bit-identical: {case}'
        assert list(got.pose.covariance) == list(want.pose.covariance), \
            f'the pose covariance is the constant given to the encoder: {case}'
        assert list(got.twist.covariance) == list(want.twist.covariance), \
            f'the twist covariance is the one given to the encoder: {case}'
        # R^T omega and R^T (omega x R e_z) by another operation order: a few ulps of |omega|.
        scale = 1.0 + float(np.linalg.norm(x[6:9])) * max(1.0, radius)
        np.testing.assert_allclose(
            _twist6(got), _twist6(want), rtol=1e-15, atol=1e-15 * scale,
            err_msg=f'the twist must be REP 105 child-frame velocities: {case}')


def test_odometry_encoder_output_reads_the_same_in_rosbags():
    # An independent CDR implementation must read the same bytes to the same message.
    rng = np.random.default_rng(7)
    for _ in range(100):
        x, stamp_ns, frame, child = _random_encoder_inputs(rng)
        cov = rng.normal(size=(6, 6))
        data = OdometryEncoder(0.1, frame, child, cov).encode(x, stamp_ns, cov.T)
        bag = TYPESTORE.deserialize_cdr(data, ODOM)
        ours = deserialize_message(data, Odometry)
        assert (bag.header.stamp.sec * NS + bag.header.stamp.nanosec) == stamp_ns
        assert (bag.header.frame_id, bag.child_frame_id) == (frame, child), \
            'rosbags must find the strings where rclpy does (same alignment)'
        assert [bag.pose.pose.position.x, bag.pose.pose.position.y, bag.pose.pose.position.z,
                bag.pose.pose.orientation.x, bag.pose.pose.orientation.y,
                bag.pose.pose.orientation.z, bag.pose.pose.orientation.w] == _pose7(ours)
        np.testing.assert_array_equal(bag.pose.covariance, cov.ravel())
        np.testing.assert_array_equal(bag.twist.covariance, cov.T.ravel())
        assert _xyz(bag.twist.twist.angular) == _xyz(ours.twist.twist.angular)


def test_joint_state_encoder_matches_joint_state_from_state():
    rng = np.random.default_rng(11)
    encoder = JointStateEncoder(JOINT_NAMES)
    for _ in range(300):
        x = _random_x(rng)
        effort = rng.normal(0.0, 3.0, 2)
        stamp_ns = _random_stamp_ns(rng)
        want = joint_state_from_state(SphereState.from_array(x), effort, ns_to_stamp(stamp_ns))
        data = encoder.encode(x[9:11], x[11:13], effort, stamp_ns)
        got = deserialize_message(data, JointState)
        assert got == want, \
            f'JointState of q {x[9:11]}, q_dot {x[11:13]}, tau {effort} at {stamp_ns} ns'


def test_joint_state_encoder_aligns_any_names_and_frame():
    # Names and frame of every length 0..12 shift the double arrays off and on 8-byte
    # boundaries; rclpy and rosbags must still find every value.
    rng = np.random.default_rng(12)
    for _ in range(300):
        names = [_random_name(rng) for _ in range(int(rng.integers(0, 5)))]
        frame = _random_name(rng)
        values = [rng.normal(size=len(names)).tolist() for _ in range(3)]
        stamp_ns = _random_stamp_ns(rng)
        data = JointStateEncoder(names, frame).encode(*values, stamp_ns)
        want = JointState(name=names, position=values[0], velocity=values[1],
                          effort=values[2])
        want.header.stamp, want.header.frame_id = ns_to_stamp(stamp_ns), frame
        assert deserialize_message(data, JointState) == want, f'names {names}, frame {frame!r}'
        bag = TYPESTORE.deserialize_cdr(data, JOINTS)
        assert (bag.header.frame_id, list(bag.name)) == (frame, names)
        for field, v in zip(('position', 'velocity', 'effort'), values):
            assert getattr(bag, field).tolist() == v, f'rosbags reads {field} of {names}'


def test_encode_effort_matches_effort_to_msg():
    rng = np.random.default_rng(13)
    for _ in range(200):
        tau = rng.normal(0.0, 10.0, 2) * 10.0 ** rng.integers(-300, 300)
        got = deserialize_message(encode_effort(tau, EFFORT_LABEL), Float64MultiArray)
        assert got == effort_to_msg(tau), f'effort_cmd of tau {tau.tolist()}'
    for _ in range(100):
        # other labels: the label's length moves data_offset and the doubles' alignment
        label, tau = _random_name(rng), rng.normal(size=2)
        data = encode_effort(tau, label)
        want = _effort_msg(tau, [(label, 2, 2)])
        assert deserialize_message(data, Float64MultiArray) == want, f'label {label!r}'
        bag = TYPESTORE.deserialize_cdr(data, EFFORT)
        assert bag.layout.dim[0].label == label and bag.data.tolist() == tau.tolist()


# -- 2. decoders against rclpy -----------------------------------------------------------------
def test_decode_odometry_reads_what_rclpy_serializes():
    rng = np.random.default_rng(21)
    for _ in range(300):
        msg = _random_odometry(rng)
        stamp_ns, frame, child, pose, twist = decode_odometry(serialize_message(msg))
        assert stamp_ns == _stamp_ns(msg.header), 'stamp: sec * 1e9 + nanosec'
        assert (frame, child) == (msg.header.frame_id, msg.child_frame_id)
        assert list(pose) == _pose7(msg), 'pose (x, y, z, qx, qy, qz, qw) bit for bit'
        assert list(twist) == _twist6(msg).tolist(), \
            'twist (linear, angular) bit for bit, after skipping the pose covariance'
        assert decode_stamp_ns(serialize_message(msg)) == stamp_ns


def test_decode_joint_state_reads_what_rclpy_serializes():
    rng = np.random.default_rng(22)
    for _ in range(300):
        msg = _random_joint_state(rng)
        stamp_ns, frame, names, position, velocity, effort = decode_joint_state(
            serialize_message(msg))
        assert stamp_ns == _stamp_ns(msg.header)
        assert frame == msg.header.frame_id
        assert list(names) == list(msg.name), 'names in message order'
        for field, got in (('position', position), ('velocity', velocity),
                           ('effort', effort)):
            assert list(got) == list(getattr(msg, field)), \
                f'{field} of {len(getattr(msg, field))} values for {len(msg.name)} names'


def _joints_with_extras(rng, q, q_dot):
    """Return JOINT_NAMES with ``q``, ``q_dot`` plus unrelated joints, in random order."""
    names = list(JOINT_NAMES) + [f'wheel_{i}' for i in range(int(rng.integers(0, 4)))]
    pos = list(q) + rng.normal(size=len(names) - 2).tolist()
    vel = list(q_dot) + rng.normal(size=len(names) - 2).tolist()
    order = rng.permutation(len(names)) if rng.random() < 0.7 else np.arange(len(names))
    msg = JointState(name=[names[i] for i in order], position=[pos[i] for i in order],
                     velocity=[vel[i] for i in order])
    if rng.random() < 0.5:
        msg.effort = rng.normal(size=len(names)).tolist()
    return msg


def test_state_array_matches_state_from_messages():
    # Any accepted pair of messages (quaternion of norm 0.6..1.4, joints in any order with
    # extra joints) must give the state the rclpy-object path gives.
    rng = np.random.default_rng(23)
    for i in range(300):
        odom = _random_odometry(rng, quat_norm=1.0 if i % 2 else float(rng.uniform(0.6, 1.4)))
        joints = _joints_with_extras(rng, rng.uniform(-1.5, 1.5, 2), rng.normal(0.0, 5.0, 2))
        want = state_from_messages(odom, joints).to_array()
        got = state_array(decode_odometry(serialize_message(odom)),
                          decode_joint_state(serialize_message(joints)), JOINT_NAMES)
        scale = 1.0 + np.linalg.norm(want[6:9])
        np.testing.assert_allclose(
            got, want, rtol=1e-15, atol=1e-15 * scale,
            err_msg=f'state from odom {_pose7(odom)} and joints {list(joints.name)}: '
                    'omega rotated back to floor axes, unit quaternion, joints by name')


def test_decode_effort_reads_effort_to_msg():
    rng = np.random.default_rng(24)
    for _ in range(200):
        tau = rng.normal(0.0, 10.0, 2)
        got = decode_effort(serialize_message(effort_to_msg(tau)))
        assert got.tolist() == tau.tolist(), 'effort_cmd data [tau1, tau2] bit for bit'
    # The layout is only skipped: no dimension, several, any labels, a data offset.
    for _ in range(100):
        dims = [(_random_name(rng), int(rng.integers(0, 5)), int(rng.integers(0, 5)))
                for _ in range(int(rng.integers(0, 4)))]
        msg = _effort_msg(rng.normal(size=2), dims)
        msg.layout.data_offset = int(rng.integers(0, 2 ** 32))
        assert decode_effort(serialize_message(msg)).tolist() == list(msg.data), f'{dims}'


# -- 3. big-endian CDR and rosbags as the encoder -----------------------------------------------
class _BigEndianWriter:
    """Hand-written big-endian CDR (encapsulation 00 00 00 00), aligned as XCDR1."""

    def __init__(self):
        self.buf = bytearray(b'\x00\x00\x00\x00')

    def put(self, fmt, *values, align):
        self.buf += b'\xAA' * ((-(len(self.buf) - 4)) % align)   # junk padding, as rmw
        self.buf += struct.pack('>' + fmt, *values)

    def string(self, text):
        data = text.encode() + b'\x00'
        self.put('I', len(data), align=4)
        self.buf += data

    def doubles(self, values):
        self.put('I', len(values), align=4)
        if values:
            self.put(f'{len(values)}d', *values, align=8)


def test_hand_built_big_endian_messages_decode():
    rng = np.random.default_rng(31)
    for _ in range(100):
        names = [_random_name(rng) for _ in range(int(rng.integers(0, 5)))]
        frame, stamp_ns = _random_name(rng), _random_stamp_ns(rng)
        values = [rng.normal(size=len(names)).tolist() for _ in range(3)]
        w = _BigEndianWriter()
        w.put('iI', *divmod(stamp_ns, NS), align=4)
        w.string(frame)
        w.put('I', len(names), align=4)
        for name in names:
            w.string(name)
        for v in values:
            w.doubles(v)
        got = decode_joint_state(bytes(w.buf))
        assert got == (stamp_ns, frame, tuple(names), *map(tuple, values)), \
            f'big-endian JointState, names {names}, frame {frame!r}'
        label, tau = _random_name(rng), rng.normal(size=2).tolist()
        w = _BigEndianWriter()
        w.put('I', 1, align=4)
        w.string(label)
        w.put('III', 2, 2, 0, align=4)
        w.doubles(tau)
        assert decode_effort(bytes(w.buf)).tolist() == tau, f'big-endian effort, {label!r}'


def _bag_odometry(msg):
    t = TYPESTORE.types
    vec, quat = t['geometry_msgs/msg/Vector3'], t['geometry_msgs/msg/Quaternion']
    p, tw = msg.pose.pose, msg.twist.twist
    header = t['std_msgs/msg/Header'](
        stamp=t['builtin_interfaces/msg/Time'](sec=msg.header.stamp.sec,
                                               nanosec=msg.header.stamp.nanosec),
        frame_id=msg.header.frame_id)
    pose = t['geometry_msgs/msg/Pose'](
        position=t['geometry_msgs/msg/Point'](x=p.position.x, y=p.position.y, z=p.position.z),
        orientation=quat(x=p.orientation.x, y=p.orientation.y, z=p.orientation.z,
                         w=p.orientation.w))
    twist = t['geometry_msgs/msg/Twist'](linear=vec(*_xyz(tw.linear)),
                                         angular=vec(*_xyz(tw.angular)))
    return t[ODOM](
        header=header, child_frame_id=msg.child_frame_id,
        pose=t['geometry_msgs/msg/PoseWithCovariance'](
            pose=pose, covariance=np.array(msg.pose.covariance)),
        twist=t['geometry_msgs/msg/TwistWithCovariance'](
            twist=twist, covariance=np.array(msg.twist.covariance)))


def _bag_joint_state(msg):
    t = TYPESTORE.types
    header = t['std_msgs/msg/Header'](
        stamp=t['builtin_interfaces/msg/Time'](sec=msg.header.stamp.sec,
                                               nanosec=msg.header.stamp.nanosec),
        frame_id=msg.header.frame_id)
    return t[JOINTS](header=header, name=list(msg.name),
                     position=np.array(msg.position, dtype=float),
                     velocity=np.array(msg.velocity, dtype=float),
                     effort=np.array(msg.effort, dtype=float))


@pytest.mark.parametrize('little_endian', [True, False])
def test_rosbags_serialized_messages_decode_in_both_byte_orders(little_endian):
    rng = np.random.default_rng(32)
    for _ in range(100):
        odom = _random_odometry(rng)
        joints = _joints_with_extras(rng, rng.uniform(-1.5, 1.5, 2), rng.normal(size=2))
        joints.header.frame_id = _random_name(rng)
        odom_cdr = bytes(TYPESTORE.serialize_cdr(_bag_odometry(odom), ODOM,
                                                 little_endian=little_endian))
        joints_cdr = bytes(TYPESTORE.serialize_cdr(_bag_joint_state(joints), JOINTS,
                                                   little_endian=little_endian))
        assert odom_cdr[:2] == (b'\x00\x01' if little_endian else b'\x00\x00')
        assert decode_odometry(odom_cdr) == decode_odometry(serialize_message(odom)), \
            'rosbags and rclpy bytes of one Odometry decode alike'
        assert decode_joint_state(joints_cdr) == decode_joint_state(serialize_message(joints))
        np.testing.assert_allclose(
            state_array(decode_odometry(odom_cdr), decode_joint_state(joints_cdr), JOINT_NAMES),
            state_from_messages(odom, joints).to_array(), rtol=1e-15, atol=1e-14)
        tau = rng.normal(size=2)
        t = TYPESTORE.types
        bag_effort = t[EFFORT](
            layout=t['std_msgs/msg/MultiArrayLayout'](
                dim=[t['std_msgs/msg/MultiArrayDimension'](label=EFFORT_LABEL, size=2,
                                                           stride=2)],
                data_offset=0),
            data=tau)
        effort_cdr = bytes(TYPESTORE.serialize_cdr(bag_effort, EFFORT,
                                                   little_endian=little_endian))
        assert decode_effort(effort_cdr).tolist() == tau.tolist()


# -- 4. bad input: InvalidInputError, never another exception -----------------------------------
def _valid_messages():
    rng = np.random.default_rng(41)
    x = _random_x(rng)
    odom = OdometryEncoder(0.1, 'odom', 'base_link').encode(x, MAX_STAMP_NS)
    joints = JointStateEncoder(JOINT_NAMES).encode(x[9:11], x[11:13], [0.5, -0.5], 123)
    effort = encode_effort([0.1, -0.2], EFFORT_LABEL)
    return {'odometry': (decode_odometry, odom), 'joint_state': (decode_joint_state, joints),
            'effort': (decode_effort, effort)}


@pytest.mark.parametrize('kind', ['odometry', 'joint_state', 'effort'])
def test_every_truncation_is_refused(kind):
    decode, data = _valid_messages()[kind]
    decode(data)                           # the whole message decodes
    for n in range(len(data)):
        with pytest.raises(InvalidInputError):
            decode(data[:n])
            pytest.fail(f'{kind} cut to {n} of {len(data)} bytes was accepted')


@pytest.mark.parametrize('kind', ['odometry', 'joint_state', 'effort'])
@pytest.mark.parametrize('header', [b'\x00\x07\x00\x00', b'\x00\x03\x00\x00',
                                    b'\x01\x01\x00\x00', b'\x00\x02\x00\x00'])
def test_other_encapsulations_are_refused(kind, header):
    # Only plain CDR (XCDR1, 00 00 / 00 01) has this layout; PL_CDR and XCDR2 do not.
    decode, data = _valid_messages()[kind]
    with pytest.raises(InvalidInputError, match='encapsulation'):
        decode(header + data[4:])


def _decode_or_refuse(decode, data):
    """Return what ``decode`` makes of ``data``, or None if it refuses with InvalidInputError."""
    try:
        result = decode(data)
    except InvalidInputError:
        return None
    if decode is decode_odometry:
        assert len(result) == 5 and len(result[3]) == 7 and len(result[4]) == 6, \
            'an accepted Odometry has a 7-element pose and a 6-element twist'
    elif decode is decode_joint_state:
        assert len(result) == 6 and all(isinstance(v, tuple) for v in result[2:]), \
            'an accepted JointState has tuples of names and values'
    elif decode is decode_effort:
        assert result.shape == (2,) and np.all(np.isfinite(result)), \
            'an accepted effort_cmd is two finite torques'
    else:
        assert isinstance(result, int), 'a stamp is integer nanoseconds'
    return result


DECODERS = (decode_odometry, decode_joint_state, decode_effort, decode_stamp_ns)


@DERANDOMIZED
@given(st.binary(max_size=600), st.binary(max_size=600), st.booleans())
def test_garbage_is_refused_or_decoded_never_crashes(a, b, little_endian):
    # Garbage with a valid header goes past the first check into the field readers; what is
    # decoded from it and accepted by state_array must be a finite state.
    header = b'\x00\x01\x00\x00' if little_endian else b'\x00\x00\x00\x00'
    for data in (a, header + a):
        for decode in DECODERS:
            _decode_or_refuse(decode, data)
    odom = _decode_or_refuse(decode_odometry, header + a)
    joints = _decode_or_refuse(decode_joint_state, header + b)
    if odom is not None and joints is not None:
        try:
            x = state_array(odom, joints, JOINT_NAMES)
        except InvalidInputError:
            return
        assert x.shape == (13,) and np.all(np.isfinite(x)), f'accepted state {x}'


@DERANDOMIZED
@given(st.integers(0, 10_000), st.binary(min_size=1, max_size=8))
def test_corrupted_valid_messages_are_refused_or_decoded(position, junk):
    # Overwritten bytes inside real messages (counts, lengths, header) exercise every check.
    for decode, data in _valid_messages().values():
        i = position % len(data)
        _decode_or_refuse(decode, data[:i] + junk + data[i + len(junk):])
        _decode_or_refuse(decode_stamp_ns, data[:i] + junk + data[i + len(junk):])


@pytest.mark.parametrize('tau', [[0.1, 0.2, 0.3], [math.nan, 0.0], [0.0, math.inf], [0.5],
                                 [], ['a', 'b']])
def test_bad_torques_are_refused_on_both_ends(tau):
    with pytest.raises(InvalidInputError):
        encode_effort(tau, EFFORT_LABEL)
        pytest.fail(f'encode_effort accepted {tau}')
    values = [v for v in tau if isinstance(v, float)]
    msg = _effort_msg(values, [(EFFORT_LABEL, 2, 2)])
    if len(values) == 2 and all(math.isfinite(v) for v in values):
        return
    with pytest.raises(InvalidInputError, match='effort_cmd'):
        decode_effort(serialize_message(msg))
        pytest.fail(f'decode_effort accepted {values}')


def _state_pair(**changes):
    """Serialize a valid odom and joint_states, with fields changed; return both decoded."""
    odom = odometry_from_state(SphereState(quaternion=[0.1, 0.2, 0.3, 0.927]), ns_to_stamp(5),
                               0.1)
    joints = joint_state_from_state(SphereState(q=[0.1, 0.2]), [0.0, 0.0], ns_to_stamp(5))
    p = odom.pose.pose
    for key, value in changes.items():
        if key in ('name', 'position', 'velocity'):
            setattr(joints, key, value)
        elif key == 'quaternion':
            p.orientation.x, p.orientation.y, p.orientation.z, p.orientation.w = value
        elif key == 'xy':
            p.position.x, p.position.y = value
        elif key == 'omega':
            odom.twist.twist.angular.x = value
    return odom, joints


BAD_STATES = {
    'missing joint': {'name': ['pendulum_q1', 'wheel'], 'position': [0.0, 0.0],
                      'velocity': [0.0, 0.0]},
    'position shorter than names': {'position': [0.0]},
    'no velocities': {'velocity': []},
    'more velocities than names': {'velocity': [0.0, 0.0, 0.0]},
    'NaN quaternion': {'quaternion': [math.nan, 0.0, 0.0, 1.0]},
    'zero quaternion': {'quaternion': [0.0, 0.0, 0.0, 0.0]},
    'quaternion of norm 2': {'quaternion': [0.0, 0.0, 0.0, 2.0]},
    'quaternion of norm 0.4': {'quaternion': [0.0, 0.4, 0.0, 0.0]},
    'NaN position': {'xy': [math.nan, 0.0]},
    'infinite position': {'xy': [0.0, -math.inf]},
    'NaN angular velocity': {'omega': math.nan},
    'NaN gimbal angle': {'position': [0.0, math.nan]},
    'infinite gimbal rate': {'velocity': [math.inf, 0.0]},
    'infinite gimbal angle q2': {'position': [0.0, math.inf]},
    'gimbal singularity q2 = pi/2': {'position': [0.0, math.pi / 2]},
}


@pytest.mark.parametrize('case', sorted(BAD_STATES))
def test_state_array_refuses_what_state_from_messages_refuses(case):
    odom, joints = _state_pair(**BAD_STATES[case])
    with pytest.raises(InvalidInputError):
        state_from_messages(odom, joints)
        pytest.fail(f'the reference accepts {case}: the case is not bad')
    fields = decode_odometry(serialize_message(odom)), decode_joint_state(
        serialize_message(joints))
    with pytest.raises(InvalidInputError):
        state_array(*fields, JOINT_NAMES)
        pytest.fail(f'state_array accepted a state with {case}')
    if case == 'missing joint':
        with pytest.raises(InvalidInputError, match="'pendulum_q2'"):
            state_array(*fields, JOINT_NAMES)
