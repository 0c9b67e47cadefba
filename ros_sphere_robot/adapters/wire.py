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
The 200 Hz messages as serialized CDR, without message objects: the control loop's fast path.

``odom``, ``joint_states`` and ``effort_cmd`` cross the process boundary 200 times a second
each; on these 2-core machines the CPU per message decides whether the stack keeps its loop
(docs/operation.md, "CPU budget"). Building and converting rclpy message objects is most of
that cost (measured here, quiet machine: ``odometry_from_state`` 93 us + serialisation 34 us,
``deserialize_message(Odometry)`` 129 us, ``state_from_messages`` 142 us; the generic CDR
decoder of ``rosbags`` 34 us), so the plant and the controller use raw subscriptions and raw
publications with the fixed layouts below, a few microseconds each. The conventions are
exactly those of :mod:`ros_sphere_robot.adapters.state` (REP 105 twist in the child frame,
joints by name, ``[tau1, tau2]``); ``test/adapters/test_wire.py`` checks every encoder, after
``rclpy.serialization.deserialize_message``, field by field against the message that module
builds (not byte for byte: rmw leaves arbitrary values in CDR padding), and every decoder
against ``serialize_message`` and against ``rosbags``.

CDR (XCDR1, OMG DDS-XTypes 7.4.3) as rmw_fastrtps writes it: a 4-byte encapsulation header
(``00 01 00 00``: CDR, little endian), then the fields in order, each primitive aligned to its
size counted from the end of that header; a string is a ``uint32`` length including the
terminating NUL, then the bytes; a sequence a ``uint32`` count, then the elements; a fixed
array (the covariances) just the elements. Big-endian data (``00 00``) is decoded as well.
"""

from __future__ import annotations

import math
import struct
from typing import Sequence

import numpy as np
from numpy.typing import NDArray

from ros_sphere_robot.core.errors import InvalidInputError
from ros_sphere_robot.core.kinematics import quat_matrix_scalar

__all__ = ['CdrReader', 'OdometryEncoder', 'JointStateEncoder', 'encode_effort', 'decode_effort',
           'decode_stamp_ns', 'decode_odometry', 'decode_joint_state', 'state_array',
           'OdometryFields', 'JointStateFields']

_HEADER_LE = b'\x00\x01\x00\x00'
_NS = 1_000_000_000
FloatArray = NDArray[np.float64]


class OdometryFields(tuple):
    """Decoded ``Odometry``: ``(stamp_ns, frame_id, child_frame_id, pose7, twist6)``."""

    __slots__ = ()


class JointStateFields(tuple):
    """Decoded ``JointState``: ``(stamp_ns, frame_id, names, position, velocity, effort)``."""

    __slots__ = ()


def _pad(offset: int, align: int) -> int:
    """Return the padding that aligns ``offset`` (counted after the encapsulation header)."""
    return (-offset) % align


class _Writer:
    """Append CDR fields to a growing buffer (little endian), tracking the alignment."""

    def __init__(self) -> None:
        self.buf = bytearray()

    def align(self, n: int) -> None:
        self.buf += b'\x00' * _pad(len(self.buf), n)

    def string(self, text: str) -> None:
        data = text.encode('utf-8') + b'\x00'
        self.align(4)
        self.buf += struct.pack('<I', len(data)) + data

    def uint32(self, value: int) -> None:
        self.align(4)
        self.buf += struct.pack('<I', value)


def _split_stamp(stamp_ns: int) -> tuple[int, int]:
    sec, nanosec = divmod(int(stamp_ns), _NS)
    return sec, nanosec


class OdometryEncoder:
    """
    Encode the robot state as ``nav_msgs/Odometry`` CDR (``adapters.state`` conventions).

    Parameters
    ----------
    radius : float
        Shell radius R [m]: centre height and the rolling map of the twist.
    frame_id, child_frame_id : str
        Floor frame and shell frame.
    pose_covariance : array_like, shape (6, 6), optional
        Constant pose covariance (``adapters.state.pose_covariance``); default zero.

    """

    def __init__(self, radius: float, frame_id: str = 'odom', child_frame_id: str = 'base_link',
                 pose_covariance: Sequence[Sequence[float]] | None = None) -> None:
        self.radius = float(radius)
        w = _Writer()
        w.buf += b'\x00' * 8
        w.string(frame_id)
        w.string(child_frame_id)
        w.align(8)
        self._strings = bytes(w.buf[8:])
        cov = np.zeros(36) if pose_covariance is None else np.asarray(
            pose_covariance, dtype=float).reshape(36)
        self._pose_cov = struct.pack('<36d', *cov)
        self._zero_cov = b'\x00' * (36 * 8)
        self._stamp = struct.Struct('<iI')
        self._pose = struct.Struct('<7d')
        self._twist = struct.Struct('<6d')

    def encode(self, x: FloatArray, stamp_ns: int,
               twist_covariance: FloatArray | None = None) -> bytes:
        """
        Return the serialized message of state ``x`` (13,) stamped ``stamp_ns`` [ns].

        ``twist_covariance`` (6, 6) is the child-frame twist covariance (default zero).
        """
        qx, qy, qz, qw = float(x[2]), float(x[3]), float(x[4]), float(x[5])
        wx, wy, wz = float(x[6]), float(x[7]), float(x[8])
        # R^T of the (normalised) quaternion applied to omega and to v = R (w_y, -w_x, 0).
        r00, r01, r02, r10, r11, r12, r20, r21, r22 = quat_matrix_scalar(qx, qy, qz, qw)
        vx, vy = self.radius * wy, -self.radius * wx
        twist = (r00 * vx + r10 * vy, r01 * vx + r11 * vy, r02 * vx + r12 * vy,
                 r00 * wx + r10 * wy + r20 * wz, r01 * wx + r11 * wy + r21 * wz,
                 r02 * wx + r12 * wy + r22 * wz)
        cov = (self._zero_cov if twist_covariance is None
               else struct.pack('<36d', *np.asarray(twist_covariance, dtype=float).reshape(36)))
        return b''.join((_HEADER_LE, self._stamp.pack(*_split_stamp(stamp_ns)), self._strings,
                         self._pose.pack(float(x[0]), float(x[1]), self.radius, qx, qy, qz, qw),
                         self._pose_cov, self._twist.pack(*twist), cov))


class JointStateEncoder:
    """
    Encode the gimbal state as ``sensor_msgs/JointState`` CDR (joints ``JOINT_NAMES``).

    Parameters
    ----------
    names : sequence of str
        Joint names in order (``adapters.state.JOINT_NAMES``).
    frame_id : str
        Header frame (empty, as ``adapters.state.joint_state_from_state``).

    """

    def __init__(self, names: Sequence[str], frame_id: str = '') -> None:
        self._n = len(names)
        w = _Writer()
        w.buf += b'\x00' * 8
        w.string(frame_id)
        w.uint32(self._n)
        for name in names:
            w.string(name)
        self._names = bytes(w.buf[8:])
        base = len(w.buf)
        # position, velocity, effort: uint32 count, then doubles aligned to 8.
        self._arrays = []
        offset = base
        for _ in range(3):
            pad4 = _pad(offset, 4)
            offset += pad4 + 4
            # rmw's CDR aligns the doubles only when there are some (an empty sequence is
            # just its count, as decode_joint_state reads it).
            pad8 = _pad(offset, 8) if self._n else 0
            self._arrays.append((b'\x00' * pad4 + struct.pack('<I', self._n) + b'\x00' * pad8))
            offset += pad8 + 8 * self._n
        self._stamp = struct.Struct('<iI')
        self._values = struct.Struct(f'<{self._n}d')

    def encode(self, q: Sequence[float], q_dot: Sequence[float], effort: Sequence[float],
               stamp_ns: int) -> bytes:
        """Return the serialized message (positions, velocities, efforts in joint order)."""
        pack = self._values.pack
        a, b, c = self._arrays
        return b''.join((_HEADER_LE, self._stamp.pack(*_split_stamp(stamp_ns)), self._names,
                         a, pack(*q), b, pack(*q_dot), c, pack(*effort)))


class CdrReader:
    """Read CDR fields from serialized bytes (either byte order)."""

    __slots__ = ('data', 'pos', 'end')

    def __init__(self, data: bytes) -> None:
        if len(data) < 4 or data[0] != 0 or data[1] not in (0, 1):
            raise InvalidInputError('not a CDR message (bad encapsulation header)')
        self.data = data
        self.pos = 4
        self.end = '<' if data[1] == 1 else '>'

    def align(self, n: int) -> None:
        self.pos += _pad(self.pos - 4, n)

    def unpack(self, fmt: str, size: int, align: int) -> tuple:
        self.align(align)
        try:
            values = struct.unpack_from(self.end + fmt, self.data, self.pos)
        except struct.error:
            raise InvalidInputError('truncated CDR message') from None
        self.pos += size
        return values

    def string(self) -> str:
        (n,) = self.unpack('I', 4, 4)
        if n == 0 or self.pos + n > len(self.data):
            raise InvalidInputError('malformed CDR string')
        text = self.data[self.pos:self.pos + n - 1].decode('utf-8', 'replace')
        self.pos += n
        return text

    def doubles(self) -> tuple[float, ...]:
        (n,) = self.unpack('I', 4, 4)
        if n > (len(self.data) - self.pos) // 8:
            raise InvalidInputError('malformed CDR sequence')
        return self.unpack(f'{n}d', 8 * n, 8) if n else ()


def decode_stamp_ns(data: bytes) -> int:
    """Return the header stamp [ns] of a serialized message that starts with a Header."""
    r = CdrReader(data)
    sec, nanosec = r.unpack('iI', 8, 4)
    return sec * _NS + nanosec


def decode_odometry(data: bytes) -> OdometryFields:
    """
    Decode serialized ``nav_msgs/Odometry``.

    Returns
    -------
    OdometryFields
        ``(stamp_ns, frame_id, child_frame_id, pose, twist)``: pose ``(x, y, z, qx, qy, qz,
        qw)`` [m], twist ``(vx, vy, vz, wx, wy, wz)`` in the child frame [m/s, rad/s]
        (covariances are skipped).

    Raises
    ------
    InvalidInputError
        Not a (complete) serialized Odometry.

    """
    r = CdrReader(data)
    sec, nanosec = r.unpack('iI', 8, 4)
    frame_id = r.string()
    child = r.string()
    pose = r.unpack('7d', 56, 8)
    r.pos += 36 * 8
    twist = r.unpack('6d', 48, 8)
    if r.pos + 36 * 8 > len(data):         # the (skipped) twist covariance must be there too
        raise InvalidInputError('truncated CDR message')
    return OdometryFields((sec * _NS + nanosec, frame_id, child, pose, twist))


def decode_joint_state(data: bytes) -> JointStateFields:
    """
    Decode serialized ``sensor_msgs/JointState``.

    Returns
    -------
    JointStateFields
        ``(stamp_ns, frame_id, names, position, velocity, effort)`` (tuples).

    """
    r = CdrReader(data)
    sec, nanosec = r.unpack('iI', 8, 4)
    frame_id = r.string()
    (n,) = r.unpack('I', 4, 4)
    if n > len(data):
        raise InvalidInputError('malformed CDR sequence')
    names = tuple(r.string() for _ in range(n))
    position = r.doubles()
    velocity = r.doubles()
    effort = r.doubles()
    return JointStateFields((sec * _NS + nanosec, frame_id, names, position, velocity, effort))


def _joint_values(values: tuple[float, ...], names: tuple[str, ...], field: str,
                  want: Sequence[str]) -> tuple[float, ...]:
    if len(values) != len(names):
        raise InvalidInputError(f'joint_states.{field} has {len(values)} entries for '
                                f'{len(names)} names')
    if names[:len(want)] == tuple(want):
        return values[:len(want)]
    try:
        return tuple(values[names.index(n)] for n in want)
    except ValueError:
        missing = next(n for n in want if n not in names)
        raise InvalidInputError(f'joint_states lacks joint {missing!r} (has {list(names)})'
                                ) from None


def state_array(odom: OdometryFields, joints: JointStateFields,
                joint_names: Sequence[str]) -> FloatArray:
    """
    Rebuild the state array (13,) (``core/model.py`` layout) from decoded odom and joints.

    The inverse of the encoders, as ``adapters.state.state_from_messages`` (omega rotated back
    from the shell frame to floor axes).

    Raises
    ------
    InvalidInputError
        Missing joints, mismatched lengths, non-finite values, a non-unit quaternion, q2 at
        the gimbal singularity (as ``SphereState``).

    """
    _, _, _, pose, twist = odom
    x, y, _, qx, qy, qz, qw = pose
    n = qx * qx + qy * qy + qz * qz + qw * qw
    if not (math.isfinite(n) and all(math.isfinite(v) for v in twist[3:])):
        raise InvalidInputError('odom holds non-finite orientation or angular velocity')
    if not 0.25 < n < 2.25:
        raise InvalidInputError(f'odom orientation is not a unit quaternion: '
                                f'{[qx, qy, qz, qw]}')
    if not (math.isfinite(x) and math.isfinite(y)):
        raise InvalidInputError(f'odom position is not finite: {[x, y]}')
    _, _, names, position, velocity, _ = joints
    q = _joint_values(position, names, 'position', joint_names)
    q_dot = _joint_values(velocity, names, 'velocity', joint_names)
    r00, r01, r02, r10, r11, r12, r20, r21, r22 = quat_matrix_scalar(qx, qy, qz, qw)
    bx, by, bz = twist[3], twist[4], twist[5]
    out = np.empty(13)
    out[0], out[1] = x, y
    k = 1.0 / math.sqrt(n)                 # stored unit, as SphereState does
    out[2], out[3], out[4], out[5] = qx * k, qy * k, qz * k, qw * k
    out[6] = r00 * bx + r01 * by + r02 * bz
    out[7] = r10 * bx + r11 * by + r12 * bz
    out[8] = r20 * bx + r21 * by + r22 * bz
    out[9], out[10] = q
    out[11], out[12] = q_dot
    if not all(math.isfinite(v) for v in (*q, *q_dot)):
        raise InvalidInputError('joint_states holds non-finite positions or velocities')
    if abs(math.cos(q[1])) < 1e-6:        # as SphereState
        raise InvalidInputError(f'q2 = {q[1]:.6g} rad is at the gimbal singularity')
    return out


_EFFORT_PREFIX: dict[str, bytes] = {}


def encode_effort(tau: Sequence[float], label: str) -> bytes:
    """
    Return ``std_msgs/Float64MultiArray`` CDR of ``[tau1, tau2]`` with one dimension ``label``.

    Raises
    ------
    InvalidInputError
        When ``tau`` is not two finite numbers.

    """
    try:
        t1, t2 = (float(v) for v in tau)
    except (TypeError, ValueError):
        raise InvalidInputError(f'torques must be two finite numbers, got {tau!r}') from None
    if not (math.isfinite(t1) and math.isfinite(t2)):
        raise InvalidInputError(f'torques must be two finite numbers, got {list(tau)}')
    prefix = _EFFORT_PREFIX.get(label)
    if prefix is None:
        w = _Writer()
        w.uint32(1)                        # layout.dim: one MultiArrayDimension
        w.string(label)
        w.uint32(2)                        # size
        w.uint32(2)                        # stride
        w.uint32(0)                        # layout.data_offset
        w.uint32(2)                        # data: 2 doubles
        w.align(8)
        prefix = _EFFORT_PREFIX[label] = _HEADER_LE + bytes(w.buf)
    return prefix + struct.pack('<2d', t1, t2)


def decode_effort(data: bytes) -> FloatArray:
    """
    Decode serialized ``std_msgs/Float64MultiArray`` into torques (2,) [N m].

    Raises
    ------
    InvalidInputError
        When the message is malformed or does not hold exactly two finite numbers.

    """
    r = CdrReader(data)
    (n_dim,) = r.unpack('I', 4, 4)
    if n_dim > len(data):
        raise InvalidInputError('malformed CDR sequence')
    for _ in range(n_dim):
        r.string()
        r.unpack('II', 8, 4)
    r.unpack('I', 4, 4)                    # data_offset
    values = r.doubles()
    if len(values) != 2:
        raise InvalidInputError(f'effort_cmd must hold 2 torques [tau1, tau2], got '
                                f'{len(values)}')
    if not (math.isfinite(values[0]) and math.isfinite(values[1])):
        raise InvalidInputError(f'effort_cmd holds non-finite torques {list(values)}')
    return np.array(values)
