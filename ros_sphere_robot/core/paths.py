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
Goal paths: validation, simplification, the contact path from the robot, polyline segments.

Conventions
-----------
* A path is an array of poses in the floor frame, shape (N, 2) ``(x, y)`` or (N, 3)
  ``(x, y, z)`` [m]; z (a ``nav_msgs/Path`` carries it) is checked for finiteness and range
  and then ignored: the robot rolls on the floor.
* A polyline is an array of vertices, shape (M, 2) [m]. Segment k goes from vertex k to
  vertex k + 1 with heading ``a_k = atan2(dy, dx)`` [rad] (REP 103 yaw: 0 along +x,
  counter-clockwise positive), travel direction ``t_k = (cos a_k, sin a_k)`` and length
  ``L_k > 0`` [m].
* The robot rolls polylines with rest at every vertex (THESIS_NOTES Sec. 4: exact), so every
  kept vertex is a stop. :func:`simplify_path` merges nearly collinear poses so that a dense
  path from another planner (hundreds of poses) does not become hundreds of stops.

Pipeline used by the path-input node: :func:`prepare_path` = :func:`validate_path` (one clear
:class:`~ros_sphere_robot.core.errors.PathError` per bad input; duplicate poses and zero-length
segments removed and counted) -> :func:`contact_path` (start at the robot, drop leading poses
at the start) -> :func:`simplify_path` (Ramer-Douglas-Peucker within a tolerance).
"""

from __future__ import annotations

from dataclasses import dataclass
import math

import numpy as np
from numpy.typing import ArrayLike, NDArray

from ros_sphere_robot.core.errors import PathError
from ros_sphere_robot.core.parameters import check_fields, param

__all__ = ['PLAN_MODES', 'PathLimits', 'PathInfo', 'PreparedPath', 'validate_path',
           'simplify_path', 'contact_path', 'prepare_path', 'polyline_segments',
           'polyline_from_segments', 'path_length', 'validate_goal_position']

# How a contact path is rolled (the generator's and path_input's ``mode``): 'polyline' stops
# at every vertex and is exact (core.reference.plan_polyline); 'continuous' rolls a smoothed
# curve through every pose without stopping (core.reference.plan_continuous).
PLAN_MODES = ('polyline', 'continuous')


@dataclass(frozen=True)
class PathLimits:
    """
    Bounds and tolerances of goal paths (ROS parameters of the path_input node).

    Attributes
    ----------
    max_poses : int
        Largest number of poses accepted in one path [-].
    max_coordinate_m : float
        Bound on every coordinate's magnitude; larger values are taken as garbage (unset
        fields, wrong units, wrong frame) [m].
    min_segment_m : float
        Consecutive poses closer than this are duplicates (zero-length segments) [m].
    simplify_tolerance_m : float
        Poses within this distance of the simplified polyline are dropped [m]; 0 keeps every
        distinct pose.
    start_tolerance_m : float
        Leading poses within this distance of the robot's position are dropped: the contact
        path starts at the robot [m].

    """

    max_poses: int = param(5000, unit='-', low=2, high=1000000,
                           description='Largest number of poses accepted in one path.')
    max_coordinate_m: float = param(1000.0, unit='m', low=1e-3, high=1e7,
                                    description='Bound on the magnitude of every path '
                                                'coordinate; larger values are rejected.')
    min_segment_m: float = param(1e-4, unit='m', low=0.0, high=1.0,
                                 description='Consecutive poses closer than this are '
                                             'duplicates and are removed.')
    simplify_tolerance_m: float = param(0.01, unit='m', low=0.0, high=10.0,
                                        description='Poses within this distance of the '
                                                    'simplified polyline are merged away '
                                                    '(every kept pose is a stop).')
    start_tolerance_m: float = param(0.01, unit='m', low=0.0, high=10.0,
                                     description='Leading poses within this distance of the '
                                                 'robot are dropped.')

    def __post_init__(self) -> None:
        check_fields(self)


@dataclass(frozen=True)
class PathInfo:
    """
    What the path checks removed (so a node can warn once).

    Attributes
    ----------
    n_input : int
        Poses received.
    n_duplicates : int
        Poses removed as duplicates of their predecessor (zero-length segments).
    n_at_start : int
        Leading poses removed because they lie at the robot's position.
    n_simplified : int
        Poses removed by the simplification (nearly collinear).
    n_output : int
        Vertices of the resulting polyline (including the start when it was prepended).

    """

    n_input: int
    n_duplicates: int = 0
    n_at_start: int = 0
    n_simplified: int = 0
    n_output: int = 0

    def summary(self) -> str:
        """Return one line describing what was removed ('' when nothing was)."""
        parts = []
        if self.n_duplicates:
            parts.append(f'{self.n_duplicates} duplicate pose(s) / zero-length segment(s)')
        if self.n_at_start:
            parts.append(f'{self.n_at_start} leading pose(s) at the robot position')
        if self.n_simplified:
            parts.append(f'{self.n_simplified} nearly collinear pose(s)')
        if not parts:
            return ''
        return (f'path of {self.n_input} poses: removed ' + ', '.join(parts)
                + f'; {self.n_output} vertices kept')


@dataclass(frozen=True)
class PreparedPath:
    """
    A contact path ready for the reference generator.

    Attributes
    ----------
    vertices : ndarray, shape (M, 2)
        Polyline from the robot's position (vertex 0) to the goal [m]; M == 1 means the robot
        is already at the goal.
    info : PathInfo
        What the checks removed.

    """

    vertices: NDArray[np.float64]
    info: PathInfo


def _as_points(points: ArrayLike, limits: PathLimits) -> NDArray[np.float64]:
    """Check shape, finiteness, count and coordinate range; return (N, 2) float array."""
    try:
        arr = np.asarray(points, dtype=float)
    except (TypeError, ValueError) as exc:
        raise PathError(f'path must be a numeric array of poses, got {type(points).__name__}: '
                        f'{exc}') from exc
    if arr.size == 0:
        raise PathError('path is empty: it needs at least 2 poses')
    if arr.ndim != 2 or arr.shape[1] not in (2, 3):
        raise PathError(f'path must have shape (N, 2) or (N, 3), got {arr.shape}')
    n = arr.shape[0]
    if n == 1:
        raise PathError('path has a single pose: a path needs at least 2 poses '
                        '(send a single goal as a goal pose instead)')
    if n > limits.max_poses:
        raise PathError(f'path has {n} poses, more than max_poses = {limits.max_poses}')
    finite = np.isfinite(arr)
    if not np.all(finite):
        i = int(np.argmin(np.all(finite, axis=1)))
        raise PathError(f'path pose {i} is not finite (NaN or Inf): {arr[i].tolist()}')
    big = np.abs(arr) > limits.max_coordinate_m
    if np.any(big):
        i = int(np.argmax(np.any(big, axis=1)))
        raise PathError(f'path pose {i} = {arr[i].tolist()} has a coordinate beyond '
                        f'max_coordinate_m = {limits.max_coordinate_m:g} m')
    return np.ascontiguousarray(arr[:, :2])


def _dedupe(points: NDArray[np.float64], tol: float) -> NDArray[np.float64]:
    """Drop every point within ``tol`` of the last kept point (sequentially)."""
    keep = [0]
    last = points[0]
    for i in range(1, len(points)):
        if math.hypot(points[i, 0] - last[0], points[i, 1] - last[1]) > tol:
            keep.append(i)
            last = points[i]
    return points[keep]


def validate_goal_position(position: ArrayLike, limits: PathLimits) -> NDArray[np.float64]:
    """
    Check one goal position (a goal pose's) the way :func:`validate_path` checks a path's poses.

    Parameters
    ----------
    position : array_like, shape (2,) or (3,)
        Goal position [m].
    limits : PathLimits
        ``max_coordinate_m`` bounds every coordinate.

    Returns
    -------
    ndarray, shape (2,)
        The floor position (x, y) [m].

    Raises
    ------
    PathError
        Wrong shape, NaN/Inf, or a coordinate beyond ``max_coordinate_m``.

    """
    p = np.asarray(position, dtype=float)
    if p.shape not in ((2,), (3,)):
        raise PathError(f'goal position must have 2 or 3 coordinates, got shape {p.shape}')
    if not np.all(np.isfinite(p)):
        raise PathError(f'goal position is not finite (NaN or Inf): {p.tolist()}')
    if np.any(np.abs(p) > limits.max_coordinate_m):
        raise PathError(f'goal position {p.tolist()} has a coordinate beyond '
                        f'max_coordinate_m = {limits.max_coordinate_m:g} m')
    return p[:2].copy()


def validate_path(points: ArrayLike,
                  limits: PathLimits = PathLimits()) -> tuple[NDArray[np.float64], PathInfo]:
    """
    Check a goal path and remove duplicate poses.

    Parameters
    ----------
    points : array_like, shape (N, 2) or (N, 3)
        Poses in the floor frame [m]; a third column (z) is checked, then ignored.
    limits : PathLimits
        Bounds and tolerances.

    Returns
    -------
    vertices : ndarray, shape (M, 2)
        Distinct consecutive points, M >= 2 [m].
    info : PathInfo
        ``n_duplicates`` counts the poses removed as zero-length segments.

    Raises
    ------
    PathError
        One message naming the problem: empty path, a single pose, wrong shape, NaN/Inf,
        a coordinate beyond ``max_coordinate_m``, more than ``max_poses`` poses, or fewer than
        2 distinct poses.

    """
    arr = _as_points(points, limits)
    out = _dedupe(arr, limits.min_segment_m)
    if len(out) < 2:
        raise PathError(f'path has {len(arr)} poses but they all coincide (within '
                        f'min_segment_m = {limits.min_segment_m:g} m): a path needs at '
                        f'least 2 distinct poses')
    info = PathInfo(n_input=len(arr), n_duplicates=len(arr) - len(out), n_output=len(out))
    return out, info


def _segment_distances(points: NDArray[np.float64], a: NDArray[np.float64],
                       b: NDArray[np.float64]) -> NDArray[np.float64]:
    """Distances of ``points`` (K, 2) to the segment from ``a`` to ``b``."""
    ab = b - a
    denom = float(ab @ ab)
    rel = points - a
    if denom == 0.0:
        return np.hypot(rel[:, 0], rel[:, 1])
    s = np.clip(rel @ ab / denom, 0.0, 1.0)
    d = rel - s[:, None] * ab
    return np.hypot(d[:, 0], d[:, 1])


def simplify_path(vertices: ArrayLike, tolerance_m: float) -> NDArray[np.float64]:
    """
    Ramer-Douglas-Peucker simplification of a polyline (end points kept).

    Every removed vertex lies within ``tolerance_m`` of the simplified polyline (distance to
    the segment, not the infinite line, so a path that doubles back keeps its turning point).

    Parameters
    ----------
    vertices : array_like, shape (M, 2)
        Polyline [m], M >= 2.
    tolerance_m : float
        Allowed deviation [m], >= 0; 0 removes only exactly collinear interior points.

    Returns
    -------
    ndarray, shape (K, 2)
        The kept vertices, in order, K >= 2 (first and last always kept).

    Raises
    ------
    PathError
        Fewer than 2 vertices, wrong shape or a negative tolerance.

    """
    pts = np.asarray(vertices, dtype=float)
    if pts.ndim != 2 or pts.shape[1] != 2 or len(pts) < 2:
        raise PathError(f'simplify_path needs vertices of shape (M >= 2, 2), got {pts.shape}')
    if not tolerance_m >= 0.0:
        raise PathError(f'simplify_path tolerance_m must be >= 0, got {tolerance_m!r}')
    n = len(pts)
    keep = np.zeros(n, dtype=bool)
    keep[0] = keep[-1] = True
    stack = [(0, n - 1)]
    # Iterative, not recursive: a path of thousands of poses must not hit the recursion limit.
    while stack:
        i, j = stack.pop()
        if j - i < 2:
            continue
        d = _segment_distances(pts[i + 1:j], pts[i], pts[j])
        k = int(np.argmax(d))
        if d[k] > tolerance_m:
            m = i + 1 + k
            keep[m] = True
            stack.append((i, m))
            stack.append((m, j))
    return pts[keep]


def contact_path(start_xy: ArrayLike, goal_points: ArrayLike,
                 limits: PathLimits = PathLimits()) -> tuple[NDArray[np.float64], int]:
    """
    Build the contact path from the robot's position through the goal points.

    Leading goal points within ``limits.start_tolerance_m`` of the start are dropped (a
    planner's path usually begins at the robot), then the start is prepended.

    Parameters
    ----------
    start_xy : array_like, shape (2,)
        Robot position (x, y) in the floor frame [m].
    goal_points : array_like, shape (N, 2)
        Validated goal points, N >= 1 [m].
    limits : PathLimits
        ``start_tolerance_m`` and ``min_segment_m`` are used.

    Returns
    -------
    vertices : ndarray, shape (M, 2)
        Starts with ``start_xy``; M == 1 when every goal point lies at the start (nothing to
        do) [m].
    n_at_start : int
        Number of leading goal points dropped.

    Raises
    ------
    PathError
        Non-finite or mis-shaped start or goal points.

    """
    start = np.asarray(start_xy, dtype=float)
    if start.shape != (2,) or not np.all(np.isfinite(start)):
        raise PathError(f'start position must be 2 finite numbers, got {start.tolist()}')
    pts = np.asarray(goal_points, dtype=float)
    if pts.ndim != 2 or pts.shape[1] != 2 or not np.all(np.isfinite(pts)):
        raise PathError(f'goal points must be finite with shape (N, 2), got {pts.shape}')
    tol = max(limits.start_tolerance_m, limits.min_segment_m)
    dist = np.hypot(pts[:, 0] - start[0], pts[:, 1] - start[1])
    far = np.flatnonzero(dist > tol)
    first = int(far[0]) if far.size else len(pts)
    rest = pts[first:]
    vertices = np.vstack([start[None, :], rest]) if len(rest) else start[None, :].copy()
    if len(vertices) > 1:
        vertices = _dedupe(vertices, limits.min_segment_m)
    return vertices, first


def prepare_path(start_xy: ArrayLike, points: ArrayLike,
                 limits: PathLimits = PathLimits()) -> PreparedPath:
    """
    Validate, start at the robot and simplify a goal path (the path-input node's pipeline).

    Parameters
    ----------
    start_xy : array_like, shape (2,)
        Robot position (x, y) [m].
    points : array_like, shape (N, 2) or (N, 3)
        Goal path poses [m].
    limits : PathLimits
        Bounds and tolerances.

    Returns
    -------
    PreparedPath
        Polyline from the robot to the goal and the counts of removed poses.

    Raises
    ------
    PathError
        As :func:`validate_path`, or a non-finite start.

    """
    pts, info = validate_path(points, limits)
    vertices, n_at_start = contact_path(start_xy, pts, limits)
    n_before = len(vertices)
    if n_before > 2:
        vertices = simplify_path(vertices, limits.simplify_tolerance_m)
    info = PathInfo(n_input=info.n_input, n_duplicates=info.n_duplicates, n_at_start=n_at_start,
                    n_simplified=n_before - len(vertices), n_output=len(vertices))
    return PreparedPath(vertices=vertices, info=info)


def polyline_segments(vertices: ArrayLike) -> tuple[NDArray[np.float64], NDArray[np.float64]]:
    """
    Headings and lengths of the segments of a polyline.

    Parameters
    ----------
    vertices : array_like, shape (M, 2)
        Polyline [m], M >= 1.

    Returns
    -------
    headings : ndarray, shape (M - 1,)
        ``atan2(dy, dx)`` of each segment [rad].
    lengths : ndarray, shape (M - 1,)
        Segment lengths [m].

    Raises
    ------
    PathError
        Wrong shape or non-finite vertices.

    """
    pts = np.asarray(vertices, dtype=float)
    if pts.ndim != 2 or pts.shape[1] != 2 or len(pts) < 1 or not np.all(np.isfinite(pts)):
        raise PathError(f'polyline vertices must be finite with shape (M >= 1, 2), '
                        f'got {pts.shape}')
    d = np.diff(pts, axis=0)
    return np.arctan2(d[:, 1], d[:, 0]), np.hypot(d[:, 0], d[:, 1])


def polyline_from_segments(start_xy: ArrayLike, headings: ArrayLike,
                           lengths: ArrayLike) -> NDArray[np.float64]:
    """
    Vertices of the polyline that starts at ``start_xy`` and rolls the given segments.

    Parameters
    ----------
    start_xy : array_like, shape (2,)
        First vertex [m].
    headings : array_like, shape (K,)
        Segment headings [rad].
    lengths : array_like, shape (K,)
        Signed segment lengths [m] (negative: backwards along the heading).

    Returns
    -------
    ndarray, shape (K + 1, 2)
        The vertices [m].

    """
    a = np.asarray(headings, dtype=float).reshape(-1)
    L = np.asarray(lengths, dtype=float).reshape(-1)
    steps = np.column_stack([L * np.cos(a), L * np.sin(a)])
    start = np.asarray(start_xy, dtype=float).reshape(1, 2)
    return np.vstack([start, start + np.cumsum(steps, axis=0)])


def path_length(vertices: ArrayLike) -> float:
    """Return the total length of a polyline (M, 2) [m]."""
    return float(np.sum(polyline_segments(vertices)[1]))
