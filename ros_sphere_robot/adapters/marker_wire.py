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
The robot's markers as serialized CDR, patched into a template instead of built as messages.

``markers_from_state`` builds four ``Marker`` objects and rclpy serializes them: 1.6 ms per
array on this machine, most of the plant's marker cost at 10 Hz. Between two arrays only the
stamps, the two sphere positions and the four points change, and every other field (strings,
sequence lengths, colours, scales) keeps its length, so the CDR layout is fixed.
:class:`MarkersEncoder` serializes the array once with a distinct sentinel in every field
that changes, finds each sentinel's offset, and then writes the new values into a copy of that
template: the bytes are those rclpy would produce for ``markers_from_state`` of the same state
(the tests compare them).
"""

from __future__ import annotations

import struct
from typing import Sequence

from builtin_interfaces.msg import Time
from rclpy.serialization import serialize_message

from ros_sphere_robot.adapters.markers import marker_points, markers_from_state
from ros_sphere_robot.core.model import SphereParams, SphereState

__all__ = ['MarkersEncoder']

_N_MARKERS = 4
_CDR_HEADER = 4          # encapsulation header; CDR alignment counts from after it


class MarkersEncoder:
    """
    Encode the markers of a state (``markers_from_state``) as CDR bytes, fast.

    Parameters
    ----------
    params : SphereParams
        The robot (shell radius, pendulum COM distance).
    frame_id : str
        Floor frame of every marker.
    lifetime_s : float
        Marker lifetime [s].

    """

    def __init__(self, params: SphereParams, frame_id: str = 'odom',
                 lifetime_s: float = 0.5) -> None:
        self._params = params
        template = markers_from_state(SphereState.at_rest(), params, Time(), frame_id,
                                      lifetime_s)
        sentinels = iter(range(1, 1000))

        def mark(obj, field):
            value = 1.0e6 + next(sentinels) + 0.123456789
            setattr(obj, field, value)
            return value

        stamps = []
        for m in template.markers:
            sec = 0x3A000000 + next(sentinels)
            nanosec = 0x2B000000 + next(sentinels)
            m.header.stamp = Time(sec=sec, nanosec=nanosec)
            stamps.append((sec, nanosec))
        shell, stripe, rod, bob = template.markers
        doubles = [mark(p, axis) for p in (shell.pose.position, stripe.points[0],
                                           stripe.points[1], rod.points[0], rod.points[1],
                                           bob.pose.position) for axis in 'xyz']
        data = serialize_message(template)
        if data[1] != 1:
            raise RuntimeError('expected little-endian CDR from rclpy')
        self._template = bytes(data)
        self._stamp_offsets = [_find(data, struct.pack('<iI', s, n)) for s, n in stamps]
        offsets = [_find(data, struct.pack('<d', v)) for v in doubles]
        # contiguous runs (a position, a pair of points): one pack_into per run
        self._runs: list[tuple[int, int, struct.Struct]] = []
        start = 0
        for i in range(1, len(offsets) + 1):
            if i == len(offsets) or offsets[i] != offsets[i - 1] + 8:
                self._runs.append((offsets[start], start,
                                   struct.Struct(f'<{i - start}d')))
                start = i

    def encode(self, position: Sequence[float], quaternion: Sequence[float],
               q: Sequence[float], stamp_ns: int) -> bytes:
        """
        Return the serialized ``MarkerArray`` of the state.

        Parameters
        ----------
        position : array_like, shape (2,)
            Contact point (x, y) [m].
        quaternion : array_like, shape (4,)
            Shell orientation (x, y, z, w).
        q : array_like, shape (2,)
            Gimbal angles (q1, q2) [rad].
        stamp_ns : int
            Header stamp of every marker [ns] (>= 0).

        """
        centre, tip, com = marker_points(position, quaternion, q, self._params)
        values = (*centre, *centre, *tip, *centre, *com, *com)
        out = bytearray(self._template)
        for offset, first, packer in self._runs:
            packer.pack_into(out, offset, *values[first:first + packer.size // 8])
        sec, nanosec = divmod(int(stamp_ns), 1_000_000_000)
        for offset in self._stamp_offsets:
            struct.pack_into('<iI', out, offset, sec, nanosec)
        return bytes(out)


def _find(data: bytes, needle: bytes) -> int:
    """Return the one offset of ``needle`` in ``data`` (a sentinel occurs exactly once)."""
    at = data.find(needle)
    if at < _CDR_HEADER or data.find(needle, at + 1) != -1:
        raise RuntimeError('marker template: a sentinel is missing or not unique')
    return at
