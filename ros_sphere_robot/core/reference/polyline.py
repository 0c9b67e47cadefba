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
Plan the exact reference of a polyline: straight legs with rest at every vertex (Sec. 4).

Method
------
A contact path is a polyline rolled **with rest at every vertex**: at rest the hanging pendulum
is compatible with any new rolling direction, so the 3-D motion is exact (THESIS_NOTES Sec. 4;
rolling through curves is not). Each straight segment of length ``L`` is planned for the
reduced hoop-pendulum as ``phi_des = L / R`` by the geometric-phase planner under
:class:`~ros_sphere_robot.core.planner.PlanLimits` (one or several rest-to-rest swings), each
mapped to the robot by ``core/reference/swing.py``; the legs are placed on one timeline
(``ReferenceOptions.dwell_s`` of extra rest at the interior vertices) as a
:class:`~ros_sphere_robot.core.reference.trajectory.Trajectory`.

Gimbal singularity: a straight segment rolls the pendulum's shell-frame direction along a
great circle, so a long segment in an unlucky direction passes near the gimbal singularity
(limit ``ReferenceOptions.min_gimbal_cos``; the swing check raises
:class:`~ros_sphere_robot.core.errors.GimbalSingularityError`). :func:`plan_polyline` then
replaces the segment by a zigzag through the same end points (``auto_tack``: ``_tack``), or
raises it (an :class:`~ros_sphere_robot.core.errors.UnreachableError`);
:func:`~ros_sphere_robot.core.orientation.plan_to_pose` (where a zigzag would change the final
orientation) tries the next candidate polyline instead. A start at rest inside the margin gets
an escape leg first (``_escape_vertex``: 1-2 cm that tilt the gimbal axis away from the
vertical, the pendulum never nearer to it than at the start); only a start nearer than
``_ESCAPE_FLOOR`` of the margin is refused.

Bounded work: :func:`plan_polyline` takes a
:class:`~ros_sphere_robot.core.budget.WorkBudget`; its deadline is checked before every
straight leg (and every zigzag tried), so a caller (a node's executor callback) is blocked for
a bounded time whatever the path; a budget used up raises
:class:`~ros_sphere_robot.core.budget.BudgetExceededError`.

Conventions
-----------
As ``core/reference/samples.py``. Legs are planned from t = 0 and then shifted onto the
timeline; segment indices count the legs actually rolled (the escape leg and zigzag legs
included).
"""

from __future__ import annotations

import dataclasses
from dataclasses import dataclass
import math

import numpy as np
from numpy.typing import ArrayLike, NDArray

from ros_sphere_robot.core.budget import BudgetExceededError, WorkBudget
from ros_sphere_robot.core.errors import (GimbalSingularityError, InvalidInputError, PathError,
                                          SphereRobotError, UnreachableError)
from ros_sphere_robot.core.kinematics import quats_multiply, quats_to_matrices
from ros_sphere_robot.core.model import SphereParams, SphereState
from ros_sphere_robot.core.paths import polyline_segments
from ros_sphere_robot.core.planner import GeometricPhasePlanner, PlanLimits
from ros_sphere_robot.core.reduced import HoopPendulum
from ros_sphere_robot.core.reference.gimbal import start_gimbal
from ros_sphere_robot.core.reference.options import ReferenceOptions
from ros_sphere_robot.core.reference.swing import build_swing, Swing, swing_q
from ros_sphere_robot.core.reference.trajectory import Trajectory

__all__ = ['plan_polyline', 'warm_up']

FloatArray = NDArray[np.float64]


def plan_polyline(start_state: SphereState, vertices: ArrayLike,
                  params: SphereParams = SphereParams(), limits: PlanLimits = PlanLimits(),
                  options: ReferenceOptions = ReferenceOptions(),
                  planner: GeometricPhasePlanner | None = None,
                  budget: WorkBudget | None = None) -> Trajectory:
    """
    Plan the 3-D reference that rolls a polyline with rest at every vertex.

    Parameters
    ----------
    start_state : SphereState
        Start of the motion: its position and orientation are used, the robot is taken at rest
        with the pendulum hanging (its velocities are ignored; ``q`` picks the gimbal branch
        and the multiples of 2 pi).
    vertices : array_like, shape (M, 2)
        Waypoints [m], visited in order after the start position; leading vertices at the
        start (closer than 1e-9 m) are skipped, so the output of
        :func:`~ros_sphere_robot.core.paths.contact_path` can be passed directly.
    params : SphereParams
        Robot model (torques and the hoop-pendulum of the planner).
    limits : PlanLimits
        Limits from which the swing durations are chosen.
    options : ReferenceOptions
        Gimbal margin, dwell at the vertices.
    planner : GeometricPhasePlanner, optional
        Reuse a planner built for ``HoopPendulum.from_sphere(params)`` (its caches; its
        ``shape`` then overrides ``options.swing_shape``).
    budget : WorkBudget, optional
        Its deadline is checked before every leg (and zigzag) planned; none by default.

    Returns
    -------
    Trajectory
        Duration 0 (rest at the start) when there is no segment.

    Raises
    ------
    PathError
        Mis-shaped or non-finite vertices.
    UnreachableError
        A segment cannot be planned under ``limits`` or passes near the gimbal singularity
        (a :class:`~ros_sphere_robot.core.errors.GimbalSingularityError` when it is not
        tacked: ``options.auto_tack`` false, or the escape leg).
    BudgetExceededError
        The budget's deadline passed before the last leg was planned (the message says how
        many of the segments were done).

    """
    if not isinstance(start_state, SphereState):
        raise InvalidInputError(f'start_state must be a SphereState, got {type(start_state)}')
    pts = np.asarray(vertices, dtype=float)
    if pts.ndim != 2 or pts.shape[1] != 2 or not np.all(np.isfinite(pts)):
        raise PathError(f'vertices must be finite with shape (M, 2), got {pts.shape}')
    start_xy = start_state.position.copy()
    first = 0
    while first < len(pts) and np.hypot(*(pts[first] - start_xy)) <= 1e-9:
        first += 1
    poly = np.vstack([start_xy[None, :], pts[first:]])
    _, lengths = polyline_segments(poly)
    if np.any(lengths <= 1e-12):
        k = int(np.argmax(lengths <= 1e-12))
        raise PathError(f'polyline segment {k} has zero length (duplicate vertex {k + 1}); '
                        f'validate the path first')
    R = params.shell_radius
    if planner is None:
        planner = GeometricPhasePlanner(HoopPendulum.from_sphere(params),
                                        shape=options.swing_shape)
    q_start, branch, q2_offset = start_gimbal(start_state)
    c2_start = abs(math.cos(float(q_start[1])))
    escape_options = None
    if len(poly) > 1 and c2_start < options.min_gimbal_cos:
        # At rest inside the margin (a stop, a tracking deviation left it there): a short
        # first leg in the direction that tilts the gimbal axis away from the vertical
        # fastest, checked against a floor below the start, then the path from there.
        if c2_start < _ESCAPE_FLOOR * options.min_gimbal_cos:
            raise UnreachableError(
                f'at the start orientation the hanging pendulum sits at |cos q2| = '
                f'{c2_start:.3g} < {_ESCAPE_FLOOR:g} x min_gimbal_cos = '
                f'{_ESCAPE_FLOOR * options.min_gimbal_cos:g} (the first shell gimbal axis '
                f'nearly vertical: the gimbal singularity); no reference can start there')
        escape_xy = _escape_vertex(start_state.quaternion, start_xy, poly[1], c2_start,
                                   params.shell_radius, options)
        poly = np.vstack([poly[:1], escape_xy[None, :], poly[1:]])
        escape_options = dataclasses.replace(options, min_gimbal_cos=0.5 * c2_start,
                                             max_gimbal_rate_rad_s=0.0, auto_tack=False)
    swings: list[Swing] = []
    boundaries = [0.0]
    verts = [poly[0]]
    quats = [start_state.quaternion.copy()]
    t = 0.0
    q1 = float(q_start[0])
    budget = budget or WorkBudget(what='polyline plan')
    for k in range(len(poly) - 1):
        try:
            budget.check()
        except BudgetExceededError as exc:
            raise BudgetExceededError(f'{exc}: {k} of {len(poly) - 1} segment(s) planned '
                                      f'({t:.6g} s of motion)') from exc
        # legs are planned from time 0 and then placed on the timeline
        leg_options = escape_options if k == 0 and escape_options is not None else options
        try:
            legs = [_plan_leg(planner, poly[k], poly[k + 1], quats[-1], q1, branch, q2_offset,
                              len(verts) - 1, params, limits, leg_options)]
        except GimbalSingularityError as exc:
            if not leg_options.auto_tack:
                raise
            legs = _tack(planner, poly[k], poly[k + 1], quats[-1], q1, branch, q2_offset,
                         len(verts) - 1, params, limits, options, exc, budget)
        for leg in legs:
            if len(verts) > 1:
                t += options.dwell_s
                boundaries[-1] = t
            leg = _shifted(leg, t)
            swings.extend(leg.swings)
            verts.append(leg.end_xy)
            quats.append(leg.end_quat)
            q1 = leg.end_q1
            t = leg.t_end
            boundaries.append(t)
    end_q = q_start.copy()
    if swings:
        end_q = swing_q(swings[-1], np.array([swings[-1].plan.duration + 1.0]), R)[0]
    return Trajectory(params, np.array(verts), np.array(quats), swings, np.array(boundaries),
                      q_start, end_q)


#: A start nearer the gimbal singularity than this fraction of ``min_gimbal_cos`` is refused
#: (the escape leg's pendulum rates grow as 1 / |cos q2|).
_ESCAPE_FLOOR = 0.2


def _escape_vertex(quat: FloatArray, xy: FloatArray, toward: FloatArray, c2_start: float,
                   radius: float, options: ReferenceOptions) -> FloatArray:
    """
    End of the escape leg from a rest inside the gimbal margin.

    ``|cos q2|`` is the sine of the angle between the pendulum and the first gimbal axis g
    (the shell's y axis), which at rest is near the vertical here. The leg rolls about the
    horizontal axis along g's tilt: g's component along the rolling axis stays, its vertical
    part turns into the travel direction, so g tilts further from the vertical as the shell
    rolls either way, and the pendulum, which swings in the vertical plane of travel, never
    comes nearer g than at the start. It rolls the angle that brings ``|cos q2|`` at rest to
    twice ``min_gimbal_cos``, in whichever of the two headings is nearer the next vertex.
    """
    target = min(0.9, 2.0 * options.min_gimbal_cos)
    g = quats_to_matrices(quat)[:, 1]
    cos_tilt = math.sqrt(max(1e-12, 1.0 - c2_start * c2_start))
    phi = math.acos(min(1.0, math.sqrt(1.0 - target * target) / cos_tilt))
    toward_heading = math.atan2(float(toward[1] - xy[1]), float(toward[0] - xy[0]))
    if math.hypot(float(g[0]), float(g[1])) < 1e-9:
        heading = toward_heading                  # g vertical: every heading tilts it
    else:
        heading = math.atan2(-float(g[0]), float(g[1]))   # rolling axis (-sin a, cos a) = g
        if math.cos(heading - toward_heading) < 0.0:
            heading += math.pi
    length = radius * phi
    return np.array([xy[0] + length * math.cos(heading), xy[1] + length * math.sin(heading)])


@dataclass(frozen=True)
class _Leg:
    """One straight leg of the rolled polyline, planned (internal)."""

    swings: list[Swing]
    end_xy: FloatArray
    end_quat: FloatArray
    end_q1: float
    t_end: float


def _shifted(leg: _Leg, delay: float) -> _Leg:
    """Return ``leg`` started ``delay`` seconds later."""
    return _Leg(swings=[dataclasses.replace(sw, t0=sw.t0 + delay) for sw in leg.swings],
                end_xy=leg.end_xy, end_quat=leg.end_quat, end_q1=leg.end_q1,
                t_end=leg.t_end + delay)


def _plan_leg(planner: GeometricPhasePlanner, xy0: FloatArray, xy1: FloatArray,
              quat0: FloatArray, q1: float, branch: float, q2_offset: float, segment: int,
              params: SphereParams, limits: PlanLimits, options: ReferenceOptions) -> _Leg:
    """Plan the straight leg ``xy0 -> xy1`` from rest with orientation ``quat0``, from t = 0."""
    R = params.shell_radius
    t = 0.0
    dx, dy = float(xy1[0] - xy0[0]), float(xy1[1] - xy0[1])
    L = math.hypot(dx, dy)
    a = math.atan2(dy, dx)
    plans = planner.plan_with_limits(L / R, limits, options.time_quantum_s)
    swings = []
    phi0 = 0.0
    for plan in plans:
        sw = build_swing(t, plan, segment, phi0, np.asarray(xy0, dtype=float), quat0, a,
                         branch, q2_offset, q1, R, options, L)
        swings.append(sw)
        q1 = float(sw.grid_q1[-1])
        phi0 += plan.phi_end
        t += plan.duration
    # orientation at the end vertex, composed the way the swings compose it (so the
    # reference quaternion is continuous, with no sign flip, across the vertices)
    half = 0.5 * L / R
    qn = np.array([-math.sin(a) * math.sin(half), math.cos(a) * math.sin(half), 0.0,
                   math.cos(half)])
    quat1 = quats_multiply(qn, quat0)
    return _Leg(swings=swings, end_xy=np.asarray(xy1, dtype=float).copy(),
                end_quat=quat1 / np.linalg.norm(quat1), end_q1=q1, t_end=t)


def _tack(planner: GeometricPhasePlanner, xy0: FloatArray, xy1: FloatArray, quat0: FloatArray,
          q1: float, branch: float, q2_offset: float, segment: int, params: SphereParams,
          limits: PlanLimits, options: ReferenceOptions, cause: UnreachableError,
          budget: WorkBudget) -> list[_Leg]:
    """
    Replace a segment the gimbal cannot roll by a zigzag of legs (tacking), or raise.

    The segment is split into ``n`` legs (n = 2, 4, ... up to ``options.max_tack_legs``) that
    leave the straight line at +-alpha alternately and return to it every second vertex; the
    first pattern whose legs all pass the gimbal check is used. Each leg is planned from
    t = 0 (the caller places them and adds the dwell).
    """
    d = np.asarray(xy1, dtype=float) - np.asarray(xy0, dtype=float)
    L = float(np.hypot(*d))
    along = d / L
    side = np.array([-along[1], along[0]])
    for n in range(2, options.max_tack_legs + 1, 2):
        for alpha in options.tack_angles_deg:
            for sign in (1.0, -1.0):
                off = sign * (L / n) * math.tan(math.radians(alpha))
                pts = [np.asarray(xy0, dtype=float) + (j * L / n) * along
                       + (off if j % 2 else 0.0) * side for j in range(n + 1)]
                pts[-1] = np.asarray(xy1, dtype=float).copy()
                budget.check()
                legs: list[_Leg] = []
                quat, q1_leg = quat0, q1
                try:
                    for j in range(n):
                        leg = _plan_leg(planner, pts[j], pts[j + 1], quat, q1_leg, branch,
                                        q2_offset, segment + j, params, limits, options)
                        legs.append(leg)
                        quat, q1_leg = leg.end_quat, leg.end_q1
                except GimbalSingularityError:
                    continue
                return legs
    raise UnreachableError(f'{cause}; no zigzag of up to {options.max_tack_legs} legs at '
                           f'{", ".join(f"{x:g}" for x in options.tack_angles_deg)} deg '
                           f'avoids it either') from cause


def warm_up(params: SphereParams = SphereParams(), limits: PlanLimits = PlanLimits(),
            options: ReferenceOptions = ReferenceOptions()) -> None:
    """
    Plan a 1 cm move once, so that the first real plan does not pay for compilation.

    The numba kernels of the planner and the dynamics compile (or load from their cache) on
    first use; a node calls this at start. Errors are ignored: a real goal reports whatever is
    wrong with these parameters.
    """
    try:
        plan_polyline(SphereState(), np.array([[0.01, 0.0]]), params, limits, options)
    except SphereRobotError:
        pass
