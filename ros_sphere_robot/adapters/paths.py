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
Conversions between path/pose messages and numpy arrays (pure functions, one per direction).

``nav_msgs/Path`` and ``geometry_msgs/PoseStamped`` become a :class:`StampedPoses`: positions
(N, 3) [m] and quaternions (N, 4) scalar-last (x, y, z, w), the header's ``frame_id`` and its
stamp in integer nanoseconds. The conversions are faithful: NaN, Inf, absurd coordinates and
non-unit quaternions pass through unchanged, because judging them is the core's job
(:func:`ros_sphere_robot.core.paths.validate_path`), which answers with one clear message.
Per-pose headers of a ``Path`` are ignored on input (the path header counts) and copied from
the path header on output, as ``nav_msgs/Path`` users expect.
"""

from __future__ import annotations

from dataclasses import dataclass, field
import math

from builtin_interfaces.msg import Duration, Time
from geometry_msgs.msg import Pose, PoseStamped
from nav_msgs.msg import Odometry, Path
import numpy as np
from numpy.typing import ArrayLike, NDArray
from ros_sphere_robot.core.errors import InvalidInputError
from std_msgs.msg import Header

__all__ = ['StampedPoses', 'stamp_to_ns', 'ns_to_stamp', 'seconds_to_duration', 'path_to_poses',
           'poses_to_path', 'pose_stamped_to_poses', 'poses_to_pose_stamped', 'odometry_to_poses',
           'xy_to_path']

_NS = 1_000_000_000


def _identity(n: int) -> NDArray[np.float64]:
    q = np.zeros((n, 4))
    q[:, 3] = 1.0
    return q


@dataclass(frozen=True)
class StampedPoses:
    """
    A sequence of poses in one frame, as arrays.

    Attributes
    ----------
    frame_id : str
        Frame of every pose (the message header's ``frame_id``).
    stamp_ns : int
        Header stamp [ns].
    positions : ndarray, shape (N, 3)
        Positions [m].
    quaternions : ndarray, shape (N, 4)
        Orientations, scalar-last (x, y, z, w); not normalised here.

    """

    frame_id: str = ''
    stamp_ns: int = 0
    positions: NDArray[np.float64] = field(default_factory=lambda: np.zeros((0, 3)))
    quaternions: NDArray[np.float64] = field(default_factory=lambda: np.zeros((0, 4)))

    def __post_init__(self) -> None:
        pos = np.asarray(self.positions, dtype=float).reshape(-1, 3)
        quat = np.asarray(self.quaternions, dtype=float).reshape(-1, 4)
        if len(pos) != len(quat):
            raise InvalidInputError(f'positions ({len(pos)}) and quaternions ({len(quat)}) '
                                    'must have the same length')
        object.__setattr__(self, 'positions', pos)
        object.__setattr__(self, 'quaternions', quat)
        object.__setattr__(self, 'stamp_ns', int(self.stamp_ns))

    def __len__(self) -> int:
        """Return the number of poses."""
        return len(self.positions)

    @property
    def xy(self) -> NDArray[np.float64]:
        """Floor-plane positions (N, 2) [m] (z dropped)."""
        return self.positions[:, :2]


def stamp_to_ns(stamp: Time) -> int:
    """Return a ``builtin_interfaces/Time`` as integer nanoseconds."""
    return int(stamp.sec) * _NS + int(stamp.nanosec)


def ns_to_stamp(stamp_ns: int) -> Time:
    """Return integer nanoseconds as a ``builtin_interfaces/Time`` (non-negative)."""
    stamp_ns = max(0, int(stamp_ns))
    return Time(sec=stamp_ns // _NS, nanosec=stamp_ns % _NS)


def seconds_to_duration(seconds: float) -> Duration:
    """Return ``seconds`` (finite, >= 0, else ``InvalidInputError``) as a Duration (ns < 1e9)."""
    if not (math.isfinite(seconds) and seconds >= 0.0):
        raise InvalidInputError(f'a duration must be finite and >= 0 s, got {seconds!r}')
    sec, nanosec = divmod(int(round(seconds * _NS)), _NS)
    return Duration(sec=sec, nanosec=nanosec)


def _pose_to_arrays(pose: Pose) -> tuple[list[float], list[float]]:
    p, o = pose.position, pose.orientation
    return [p.x, p.y, p.z], [o.x, o.y, o.z, o.w]


def _arrays_to_pose(position: NDArray[np.float64], quaternion: NDArray[np.float64]) -> Pose:
    pose = Pose()
    pose.position.x, pose.position.y, pose.position.z = (float(v) for v in position)
    (pose.orientation.x, pose.orientation.y, pose.orientation.z,
     pose.orientation.w) = (float(v) for v in quaternion)
    return pose


def path_to_poses(msg: Path) -> StampedPoses:
    """
    Convert a ``nav_msgs/Path`` to arrays.

    Parameters
    ----------
    msg : nav_msgs.msg.Path
        The path; its header gives the frame and stamp.

    Returns
    -------
    StampedPoses
        N = ``len(msg.poses)`` (0 for an empty path).

    """
    pos = np.zeros((len(msg.poses), 3))
    quat = np.zeros((len(msg.poses), 4))
    for i, ps in enumerate(msg.poses):
        pos[i], quat[i] = _pose_to_arrays(ps.pose)
    return StampedPoses(frame_id=msg.header.frame_id, stamp_ns=stamp_to_ns(msg.header.stamp),
                        positions=pos, quaternions=quat)


def poses_to_path(poses: StampedPoses) -> Path:
    """
    Convert arrays to a ``nav_msgs/Path`` (each pose carries the path's header).

    Parameters
    ----------
    poses : StampedPoses
        Frame, stamp and poses.

    Returns
    -------
    nav_msgs.msg.Path

    """
    header = Header(frame_id=poses.frame_id, stamp=ns_to_stamp(poses.stamp_ns))
    msg = Path(header=header)
    msg.poses = [PoseStamped(header=header, pose=_arrays_to_pose(p, q))
                 for p, q in zip(poses.positions, poses.quaternions)]
    return msg


def pose_stamped_to_poses(msg: PoseStamped) -> StampedPoses:
    """Convert a ``geometry_msgs/PoseStamped`` to a :class:`StampedPoses` of one pose."""
    p, q = _pose_to_arrays(msg.pose)
    return StampedPoses(frame_id=msg.header.frame_id, stamp_ns=stamp_to_ns(msg.header.stamp),
                        positions=np.array([p]), quaternions=np.array([q]))


def poses_to_pose_stamped(poses: StampedPoses, index: int = -1) -> PoseStamped:
    """
    Convert one pose of a :class:`StampedPoses` to a ``geometry_msgs/PoseStamped``.

    Parameters
    ----------
    poses : StampedPoses
        Frame, stamp and poses (at least one).
    index : int
        Which pose (default: the last).

    Returns
    -------
    geometry_msgs.msg.PoseStamped

    """
    header = Header(frame_id=poses.frame_id, stamp=ns_to_stamp(poses.stamp_ns))
    return PoseStamped(header=header,
                       pose=_arrays_to_pose(poses.positions[index], poses.quaternions[index]))


def odometry_to_poses(msg: Odometry) -> StampedPoses:
    """
    Return the pose of a ``nav_msgs/Odometry`` (the shell centre and orientation).

    The twist is not converted (see :func:`ros_sphere_robot.adapters.state.state_from_messages`
    for the full state); a path's start needs only the pose.
    """
    p, q = _pose_to_arrays(msg.pose.pose)
    return StampedPoses(frame_id=msg.header.frame_id, stamp_ns=stamp_to_ns(msg.header.stamp),
                        positions=np.array([p]), quaternions=np.array([q]))


def xy_to_path(points: ArrayLike, frame_id: str, stamp_ns: int, z: float = 0.0,
               quaternions: ArrayLike | None = None) -> Path:
    """
    Build a ``nav_msgs/Path`` from floor points.

    Parameters
    ----------
    points : array_like, shape (N, 2)
        Floor positions (x, y) [m].
    frame_id : str
        Header frame.
    stamp_ns : int
        Header stamp [ns].
    z : float
        Height given to every pose [m] (0: the floor; the shell radius: the centre).
    quaternions : array_like, shape (N, 4), optional
        Orientations (x, y, z, w); identity when omitted.

    Returns
    -------
    nav_msgs.msg.Path

    """
    xy = np.asarray(points, dtype=float).reshape(-1, 2)
    pos = np.column_stack([xy, np.full(len(xy), float(z))])
    quat = _identity(len(xy)) if quaternions is None else np.asarray(quaternions, dtype=float)
    return poses_to_path(StampedPoses(frame_id=frame_id, stamp_ns=stamp_ns, positions=pos,
                                      quaternions=quat))
