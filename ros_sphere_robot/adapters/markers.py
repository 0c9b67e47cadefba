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
RViz markers of the robot: the shell, a stripe that shows it rolling, and the pendulum.

``markers_from_state`` builds a ``visualization_msgs/MarkerArray`` in the floor frame:

===  ============  =========================================================================
id   type          what
===  ============  =========================================================================
0    SPHERE        the shell, diameter 2 R, translucent, centred at (x, y, R)
1    ARROW         the shell's body x axis from the centre to the surface (shows rolling)
2    LINE_LIST     the pendulum rod, from the centre to its COM (length l_c)
3    SPHERE        the pendulum COM
===  ============  =========================================================================

Each marker has a lifetime, so the robot disappears from RViz when the simulator stops.
"""

from __future__ import annotations

import math
from typing import Sequence

from builtin_interfaces.msg import Time
from geometry_msgs.msg import Point

from ros_sphere_robot.adapters.paths import seconds_to_duration
from ros_sphere_robot.core.kinematics import quat_matrix_scalar
from ros_sphere_robot.core.model import SphereParams, SphereState

from std_msgs.msg import ColorRGBA
from visualization_msgs.msg import Marker, MarkerArray

__all__ = ['MARKER_NAMESPACE', 'marker_points', 'markers_from_state']

MARKER_NAMESPACE = 'sphere_robot'
Point3 = tuple[float, float, float]


def _point(v: Sequence[float]) -> Point:
    return Point(x=float(v[0]), y=float(v[1]), z=float(v[2]))


def _marker(marker_id: int, kind: int, stamp: Time, frame_id: str, lifetime_s: float,
            rgba: tuple[float, float, float, float]) -> Marker:
    m = Marker(id=marker_id, type=kind, action=Marker.ADD, ns=MARKER_NAMESPACE)
    m.header.stamp = stamp
    m.header.frame_id = frame_id
    m.color = ColorRGBA(r=rgba[0], g=rgba[1], b=rgba[2], a=rgba[3])
    m.pose.orientation.w = 1.0
    m.lifetime = seconds_to_duration(lifetime_s)
    return m


def marker_points(position: Sequence[float], quaternion: Sequence[float],
                  q: Sequence[float], params: SphereParams) -> tuple[Point3, Point3, Point3]:
    """
    Return the markers' points [m], floor frame: shell centre, stripe tip, pendulum COM.

    ``position`` is the contact point (x, y), ``quaternion`` the shell orientation (x, y, z, w)
    and ``q`` the gimbal angles (q1, q2) [rad]. Scalar arithmetic (the plant draws at 10 Hz):
    the stripe is the shell's body x axis, the pendulum axis is ``R @ d(q)`` with
    ``d = (-sin q1 cos q2, sin q2, -cos q1 cos q2)`` (``core.kinematics``).
    """
    r, lc = params.shell_radius, params.pendulum_com
    cx, cy, cz = float(position[0]), float(position[1]), r
    r00, r01, r02, r10, r11, r12, r20, r21, r22 = quat_matrix_scalar(*map(float, quaternion))
    q1, q2 = float(q[0]), float(q[1])
    dx, dy, dz = -math.sin(q1) * math.cos(q2), math.sin(q2), -math.cos(q1) * math.cos(q2)
    tip = (cx + r * r00, cy + r * r10, cz + r * r20)
    com = (cx + lc * (r00 * dx + r01 * dy + r02 * dz),
           cy + lc * (r10 * dx + r11 * dy + r12 * dz),
           cz + lc * (r20 * dx + r21 * dy + r22 * dz))
    return (cx, cy, cz), tip, com


def markers_from_state(state: SphereState, params: SphereParams, stamp: Time,
                       frame_id: str = 'odom', lifetime_s: float = 0.5) -> MarkerArray:
    """
    Build the robot's markers (table in the module docstring).

    Parameters
    ----------
    state : SphereState
        The robot state to draw.
    params : SphereParams
        Provide the shell radius R and the pendulum COM distance l_c [m].
    stamp : builtin_interfaces.msg.Time
        Header stamp of every marker.
    frame_id : str
        Floor frame.
    lifetime_s : float
        Marker lifetime [s] (0: forever).

    Returns
    -------
    visualization_msgs.msg.MarkerArray
        Four markers.

    Raises
    ------
    InvalidInputError
        A negative or non-finite ``lifetime_s``.

    """
    r = params.shell_radius
    centre, tip, com = marker_points(state.position, state.quaternion, state.q, params)
    shell = _marker(0, Marker.SPHERE, stamp, frame_id, lifetime_s, (0.6, 0.8, 1.0, 0.35))
    shell.pose.position = _point(centre)
    shell.scale.x = shell.scale.y = shell.scale.z = 2.0 * r

    stripe = _marker(1, Marker.ARROW, stamp, frame_id, lifetime_s, (1.0, 0.3, 0.1, 1.0))
    stripe.points = [_point(centre), _point(tip)]
    stripe.scale.x, stripe.scale.y, stripe.scale.z = 0.08 * r, 0.16 * r, 0.2 * r

    rod = _marker(2, Marker.LINE_LIST, stamp, frame_id, lifetime_s, (0.2, 0.2, 0.2, 1.0))
    rod.points = [_point(centre), _point(com)]
    rod.scale.x = 0.06 * r

    bob = _marker(3, Marker.SPHERE, stamp, frame_id, lifetime_s, (0.9, 0.7, 0.1, 1.0))
    bob.pose.position = _point(com)
    bob.scale.x = bob.scale.y = bob.scale.z = 0.25 * r
    return MarkerArray(markers=[shell, stripe, rod, bob])
