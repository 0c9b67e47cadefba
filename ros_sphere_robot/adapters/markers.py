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

from builtin_interfaces.msg import Duration, Time
from geometry_msgs.msg import Point
import numpy as np

from ros_sphere_robot.core.kinematics import pendulum_axis, quat_to_matrix
from ros_sphere_robot.core.model import SphereParams, SphereState

from std_msgs.msg import ColorRGBA
from visualization_msgs.msg import Marker, MarkerArray

__all__ = ['MARKER_NAMESPACE', 'markers_from_state']

MARKER_NAMESPACE = 'sphere_robot'


def _point(v: np.ndarray) -> Point:
    return Point(x=float(v[0]), y=float(v[1]), z=float(v[2]))


def _marker(marker_id: int, kind: int, stamp: Time, frame_id: str, lifetime_s: float,
            rgba: tuple[float, float, float, float]) -> Marker:
    m = Marker(id=marker_id, type=kind, action=Marker.ADD, ns=MARKER_NAMESPACE)
    m.header.stamp = stamp
    m.header.frame_id = frame_id
    m.color = ColorRGBA(r=rgba[0], g=rgba[1], b=rgba[2], a=rgba[3])
    m.pose.orientation.w = 1.0
    sec = int(lifetime_s)
    m.lifetime = Duration(sec=sec, nanosec=int(round((lifetime_s - sec) * 1e9)))
    return m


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

    """
    r = params.shell_radius
    centre = np.array([state.position[0], state.position[1], r])
    shell = _marker(0, Marker.SPHERE, stamp, frame_id, lifetime_s, (0.6, 0.8, 1.0, 0.35))
    shell.pose.position = _point(centre)
    shell.scale.x = shell.scale.y = shell.scale.z = 2.0 * r

    stripe = _marker(1, Marker.ARROW, stamp, frame_id, lifetime_s, (1.0, 0.3, 0.1, 1.0))
    stripe.points = [_point(centre), _point(centre + r * quat_to_matrix(state.quaternion)[:, 0])]
    stripe.scale.x, stripe.scale.y, stripe.scale.z = 0.08 * r, 0.16 * r, 0.2 * r

    com = centre + params.pendulum_com * pendulum_axis(state.quaternion, state.q)
    rod = _marker(2, Marker.LINE_LIST, stamp, frame_id, lifetime_s, (0.2, 0.2, 0.2, 1.0))
    rod.points = [_point(centre), _point(com)]
    rod.scale.x = 0.06 * r

    bob = _marker(3, Marker.SPHERE, stamp, frame_id, lifetime_s, (0.9, 0.7, 0.1, 1.0))
    bob.pose.position = _point(com)
    bob.scale.x = bob.scale.y = bob.scale.z = 0.25 * r
    return MarkerArray(markers=[shell, stripe, rod, bob])
