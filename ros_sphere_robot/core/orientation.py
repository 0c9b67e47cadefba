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
Position and orientation goals: a polyline that rolls the shell to both (THESIS_NOTES Sec. 5).

Conventions
-----------
* Floor frame, REP 103, SI units; quaternions scalar-last (x, y, z, w), shell -> floor.
* Rolling without slipping or spinning: omega = (1/R) z x v. Along a straight segment of
  heading ``a`` (travel direction ``t = (cos a, sin a, 0)``) and signed length ``L``, the centre
  moves by ``L t`` and the shell turns by ``L / R`` about ``n = z x t = (-sin a, cos a, 0)``::

      p <- p + L t,     R_o <- Rot(n, L / R) R_o

  The robot stops at every vertex (at rest the hanging pendulum is compatible with any new
  direction, THESIS_NOTES Sec. 4), so such a polyline is exactly executable.
* A goal (position (2) and orientation (3)) gives 5 equations; N straight segments have 2N
  unknowns (headings, signed lengths). For N = 4 the system is solved by least squares from
  seeded random starts (multistart) and the shortest converged polyline is kept. The notes
  report 20/20 random goals solved with N = 4.

The residual is ``[(p_N - p_goal) / R, log(R_N R_goal^T)]`` (dimensionless, rad), so the
tolerance applies to the orientation in radians and to the position in units of R.

Bounded work: every residual evaluation is one unit of a
:class:`~ros_sphere_robot.core.budget.WorkBudget` (``PoseGoalOptions.max_evaluations``, plus
an optional deadline of the caller), so an unreachable goal is given up after a bounded
amount of work, the same on any machine; a goal farther than ``max_length_m`` is refused
before any work (no polyline is shorter than the straight distance).

:func:`plan_to_pose` turns a goal into a 3-D reference: it plans the candidate polylines with
:func:`~ros_sphere_robot.core.reference.plan_polyline` (shortest first, no tacking: a zigzag
would change the final orientation) until one keeps clear of the gimbal singularity.
"""

from __future__ import annotations

import dataclasses
from dataclasses import dataclass
import math
from typing import Callable

import numpy as np
from numpy.typing import ArrayLike, NDArray

from ros_sphere_robot.core.budget import BudgetExceededError, WorkBudget
from ros_sphere_robot.core.errors import ConvergenceError, InvalidInputError, UnreachableError
from ros_sphere_robot.core.kinematics import (matrix_to_quat_unchecked, orientation_error,
                                              quat_to_matrix)
from ros_sphere_robot.core.model import SphereParams, SphereState
from ros_sphere_robot.core.parameters import check_fields, param
from ros_sphere_robot.core.paths import polyline_segments
from ros_sphere_robot.core.planner import GeometricPhasePlanner, PlanLimits
from ros_sphere_robot.core.reduced import HoopPendulum
from ros_sphere_robot.core.reference import plan_polyline, ReferenceOptions, Trajectory
from ros_sphere_robot.core.reference.gimbal import hanging_direction

__all__ = ['PoseGoalOptions', 'PoseSolution', 'solve_pose_goal', 'pose_goal_candidates',
           'plan_to_pose', 'roll_polyline', 'roll_segments', 'orientation_error',
           'unit_quaternion']

_POSE_ATTEMPTS = 4  # multistart rounds (new seeds) of plan_to_pose before giving up


@dataclass(frozen=True)
class PoseGoalOptions:
    """
    Options of the position + orientation goal solver.

    Attributes
    ----------
    n_segments : int
        Straight segments of the polyline (2 N unknowns for 5 equations) [-].
    max_starts : int
        Random starts tried before giving up [-].
    n_solutions : int
        Stop after this many converged starts and keep the shortest polyline [-].
    tolerance : float
        Convergence: norm of the residual (position in units of R, orientation in rad) [-].
    max_length_m : float
        Longest acceptable total path length [m]; longer solutions are discarded.
    min_segment_m : float
        Segments shorter than this are merged away in the output [m].
    seed : int
        Seed of the multistart (the solver is deterministic) [-].
    max_evaluations : int
        Work budget: residual evaluations allowed for one goal, over all starts (and all
        rounds of :func:`plan_to_pose`). Ordinary goals
        take 300-1300; 50-170 us each here (with the candidates' plans), so the default
        bounds a goal to about 1-2 s. When it is used up the solver returns the solutions
        found so far, or raises :class:`BudgetExceededError` [-].

    """

    n_segments: int = param(4, unit='-', low=3, high=12,
                            description='Straight segments of the orientation-goal polyline.')
    max_starts: int = param(64, unit='-', low=1, high=10000,
                            description='Random least-squares starts tried before giving up.')
    n_solutions: int = param(4, unit='-', low=1, high=1000,
                             description='Converged starts collected; the shortest is kept.')
    tolerance: float = param(1e-10, unit='', low=1e-15, high=1e-2,
                             description='Residual norm accepted as a solution (position in '
                                         'units of R, orientation in rad).')
    max_length_m: float = param(100.0, unit='m', low=1e-3, high=1e6,
                                description='Longest acceptable total polyline length.')
    min_segment_m: float = param(1e-9, unit='m', low=0.0, high=1.0,
                                 description='Shorter solved segments are merged away.')
    seed: int = param(0, unit='-', low=0, high=2 ** 31 - 1,
                      description='Seed of the multistart.')
    max_evaluations: int = param(10000, unit='-', low=100, high=100000000,
                                 description='Work budget of one goal: residual evaluations '
                                             'over all starts; then the solutions found so '
                                             'far are used, or the goal is refused.')

    def __post_init__(self) -> None:
        check_fields(self)


@dataclass(frozen=True)
class PoseSolution:
    """
    A polyline reaching a position and orientation goal.

    Attributes
    ----------
    vertices : ndarray, shape (K + 1, 2)
        Start, then the end of each segment [m]; K = 0 when the start already is the goal.
    headings : ndarray, shape (K,)
        Segment headings [rad] (lengths are made positive by turning the heading by pi).
    lengths : ndarray, shape (K,)
        Segment lengths, > 0 [m].
    quaternions : ndarray, shape (K + 1, 4)
        Shell orientation at each vertex, (x, y, z, w).
    position_error_m : float
        Distance of the last vertex from the goal [m].
    orientation_error_rad : float
        Angle between the rolled and the goal orientation [rad].
    n_starts : int
        Random starts used.
    n_converged : int
        Starts that converged.

    """

    vertices: NDArray[np.float64]
    headings: NDArray[np.float64]
    lengths: NDArray[np.float64]
    quaternions: NDArray[np.float64]
    position_error_m: float
    orientation_error_rad: float
    n_starts: int
    n_converged: int

    @property
    def total_length_m(self) -> float:
        """Total path length [m]."""
        return float(np.sum(self.lengths))


# --- small rotation helpers (unchecked: the solver evaluates them thousands of times) ---
# kinematics has no equivalent as fast for the residual's loop (quats_to_rotvecs of
# matrix_to_quat_unchecked: 2.5x the time of _log; a rotation-vector matrix: 17x _roll_matrix).

def _log(m: NDArray[np.float64]) -> NDArray[np.float64]:
    """Rotation vector of a rotation matrix (angle in [0, pi])."""
    q = matrix_to_quat_unchecked(m)
    v = q[:3]
    s = float(np.linalg.norm(v))
    if s < 1e-300:
        return np.zeros(3)
    return 2.0 * math.atan2(s, float(q[3])) * v / s


def _roll_matrix(heading: float, angle: float) -> NDArray[np.float64]:
    """Rot(n, angle) with the horizontal axis n = (-sin a, cos a, 0)."""
    nx, ny = -math.sin(heading), math.cos(heading)
    c, s = math.cos(angle), math.sin(angle)
    k = 1.0 - c
    return np.array([[c + k * nx * nx, k * nx * ny, s * ny],
                     [k * nx * ny, c + k * ny * ny, -s * nx],
                     [-s * ny, s * nx, c]])


def roll_segments(start_xy: ArrayLike, start_quaternion: ArrayLike, headings: ArrayLike,
                  lengths: ArrayLike,
                  radius: float) -> tuple[NDArray[np.float64], NDArray[np.float64]]:
    """
    Roll the shell along straight segments (no slip, no spin, rest at each vertex).

    Parameters
    ----------
    start_xy : array_like, shape (2,)
        Start position [m].
    start_quaternion : array_like, shape (4,)
        Start orientation (x, y, z, w).
    headings : array_like, shape (K,)
        Segment headings [rad].
    lengths : array_like, shape (K,)
        Signed segment lengths [m].
    radius : float
        Shell radius R [m].

    Returns
    -------
    vertices : ndarray, shape (K + 1, 2)
        Positions at the vertices [m].
    quaternions : ndarray, shape (K + 1, 4)
        Orientations at the vertices (x, y, z, w).

    """
    a = np.asarray(headings, dtype=float).reshape(-1)
    L = np.asarray(lengths, dtype=float).reshape(-1)
    p = np.asarray(start_xy, dtype=float).reshape(2).copy()
    rot = quat_to_matrix(np.asarray(start_quaternion, dtype=float).reshape(4))
    verts = [p.copy()]
    quats = [matrix_to_quat_unchecked(rot)]
    for ak, lk in zip(a, L):
        p = p + lk * np.array([math.cos(ak), math.sin(ak)])
        rot = _roll_matrix(float(ak), float(lk) / radius) @ rot
        verts.append(p.copy())
        quats.append(matrix_to_quat_unchecked(rot))
    return np.array(verts), np.array(quats)


def roll_polyline(start_quaternion: ArrayLike, vertices: ArrayLike,
                  radius: float) -> NDArray[np.float64]:
    """
    Shell orientation at every vertex after rolling a polyline from ``start_quaternion``.

    Parameters
    ----------
    start_quaternion : array_like, shape (4,)
        Orientation at vertex 0 (x, y, z, w).
    vertices : array_like, shape (M, 2)
        Polyline [m].
    radius : float
        Shell radius R [m].

    Returns
    -------
    ndarray, shape (M, 4)
        Orientation at each vertex (x, y, z, w).

    """
    v = np.asarray(vertices, dtype=float)
    headings, lengths = polyline_segments(v)
    return roll_segments(v[0], start_quaternion, headings, lengths, radius)[1]


def _check_vec(name: str, value: ArrayLike, n: int) -> NDArray[np.float64]:
    arr = np.asarray(value, dtype=float)
    if arr.shape != (n,) or not np.all(np.isfinite(arr)):
        raise InvalidInputError(f'{name} must be {n} finite numbers, got {arr.tolist()}')
    return arr


#: Largest |norm - 1| of a quaternion accepted as a unit one (then normalised).
UNIT_NORM_TOLERANCE = 0.01


def unit_quaternion(name: str, value: ArrayLike) -> NDArray[np.float64]:
    """
    Return a (nearly) unit quaternion normalised; ``InvalidInputError`` naming ``name``.

    "Nearly" is within 1 % of unit norm, the tolerance of tf2's denormalised-quaternion check:
    rounding in a sender is normalised away, a quaternion that is not one (e.g. (0, 0, 0.5,
    0.5), norm 0.71) is refused rather than silently reinterpreted.
    """
    q = _check_vec(name, value, 4)
    norm = float(np.linalg.norm(q))
    if not abs(norm - 1.0) <= UNIT_NORM_TOLERANCE:
        raise InvalidInputError(f'{name} must be a (nearly) unit quaternion (x, y, z, w), '
                                f'got norm {norm:.3g}')
    return q / norm


def _levenberg_marquardt(fun: Callable[[NDArray[np.float64]], NDArray[np.float64]],
                         x0: NDArray[np.float64], tolerance: float,
                         max_iter: int = 100) -> tuple[NDArray[np.float64], float]:
    """
    Solve an underdetermined system fun(x) = 0 by Levenberg-Marquardt (minimum-norm steps).

    Steps ``dx = -J^T (J J^T + lam I)^-1 r`` with a forward-difference Jacobian; ``lam`` falls
    after a successful step and rises after a failed one. Returns the last iterate and its
    residual norm (the solution is polished to 1e-3 ``tolerance``).
    """
    x = x0.copy()
    r = fun(x)
    cost = float(r @ r)
    lam = 1e-3
    eps = 1e-7
    for _ in range(max_iter):
        # polish well below the tolerance: the iteration converges fast near the solution
        if math.sqrt(cost) <= 1e-3 * tolerance:
            break
        jac = np.empty((r.size, x.size))
        for j in range(x.size):
            xj = x.copy()
            xj[j] += eps
            jac[:, j] = (fun(xj) - r) / eps
        jjt = jac @ jac.T
        improved = False
        for _ in range(12):
            try:
                dx = -jac.T @ np.linalg.solve(jjt + lam * np.eye(r.size), r)
            except np.linalg.LinAlgError:
                lam *= 10.0
                continue
            x_new = x + dx
            r_new = fun(x_new)
            cost_new = float(r_new @ r_new)
            if cost_new < cost:
                x, r, cost = x_new, r_new, cost_new
                lam = max(lam / 10.0, 1e-12)
                improved = True
                break
            lam *= 10.0
        if not improved:
            break
    return x, math.sqrt(cost)


def solve_pose_goal(start_xy: ArrayLike, start_quaternion: ArrayLike, goal_xy: ArrayLike,
                    goal_quaternion: ArrayLike, radius: float,
                    options: PoseGoalOptions = PoseGoalOptions(),
                    budget: WorkBudget | None = None) -> PoseSolution:
    """
    Find a polyline that rolls the shell to a goal position and orientation.

    Parameters
    ----------
    start_xy : array_like, shape (2,)
        Start position [m].
    start_quaternion : array_like, shape (4,)
        Start orientation (x, y, z, w).
    goal_xy : array_like, shape (2,)
        Goal position [m].
    goal_quaternion : array_like, shape (4,)
        Goal orientation (x, y, z, w).
    radius : float
        Shell radius R [m].
    options : PoseGoalOptions
        Segments, multistart and tolerances.
    budget : WorkBudget, optional
        Work budget, one unit per residual evaluation; default
        ``WorkBudget(options.max_evaluations)``. Pass one with a deadline to bound the time.

    Returns
    -------
    PoseSolution
        The shortest converged polyline (segments merged where shorter than
        ``options.min_segment_m``).

    Raises
    ------
    InvalidInputError
        Non-finite or mis-shaped inputs, a non-unit quaternion, a non-positive radius.
    ConvergenceError
        No start converged within ``options.max_starts`` starts.
    UnreachableError
        Every converged polyline is longer than ``options.max_length_m``, or the goal is
        farther than that (refused at once).
    BudgetExceededError
        The budget ran out before any start converged (a :class:`ConvergenceError`).

    References
    ----------
    THESIS_NOTES Sec. 5; Li & Canny (1990); Mukherjee et al. (2002).

    """
    return pose_goal_candidates(start_xy, start_quaternion, goal_xy, goal_quaternion, radius,
                                options, budget)[0]


def pose_goal_candidates(start_xy: ArrayLike, start_quaternion: ArrayLike, goal_xy: ArrayLike,
                         goal_quaternion: ArrayLike, radius: float,
                         options: PoseGoalOptions = PoseGoalOptions(),
                         budget: WorkBudget | None = None) -> list[PoseSolution]:
    """
    Return the converged polylines to a pose goal, shortest first.

    Same method and arguments as :func:`solve_pose_goal`; up to ``options.n_solutions``
    solutions (a caller with further constraints, such as the gimbal check of the reference
    generator, tries them in order).

    Returns
    -------
    list of PoseSolution
        At least one; fewer than ``options.n_solutions`` when the budget ran out after some
        start converged.

    Raises
    ------
    InvalidInputError, ConvergenceError, UnreachableError, BudgetExceededError
        As :func:`solve_pose_goal`.

    """
    p0 = _check_vec('start_xy', start_xy, 2)
    q0 = unit_quaternion('start_quaternion', start_quaternion)
    pg = _check_vec('goal_xy', goal_xy, 2)
    qg = unit_quaternion('goal_quaternion', goal_quaternion)
    if not (math.isfinite(radius) and radius > 0.0):
        raise InvalidInputError(f'radius must be positive and finite, got {radius!r}')
    if budget is None:
        budget = WorkBudget(options.max_evaluations, what='pose goal')
    dist = float(np.linalg.norm(pg - p0))
    if dist > options.max_length_m:
        # No polyline is shorter than the straight line: refused before any work.
        raise UnreachableError(
            f'pose goal: the goal is {dist:.6g} m away, farther than max_length_m = '
            f'{options.max_length_m:g} m (the longest polyline accepted)')
    r0 = quat_to_matrix(q0)
    rg_t = quat_to_matrix(qg).T
    n = options.n_segments

    def residual(x: NDArray[np.float64]) -> NDArray[np.float64]:
        budget.spend()
        p = p0.copy()
        rot = r0
        for k in range(n):
            a, lk = float(x[k]), float(x[n + k])
            p = p + lk * np.array([math.cos(a), math.sin(a)])
            rot = _roll_matrix(a, lk / radius) @ rot
        return np.concatenate([(p - pg) / radius, _log(rot @ rg_t)])

    if float(np.linalg.norm(residual(np.zeros(2 * n)))) <= options.tolerance:
        return [PoseSolution(vertices=p0[None, :].copy(), headings=np.zeros(0),
                             lengths=np.zeros(0), quaternions=q0[None, :].copy(),
                             position_error_m=float(np.linalg.norm(p0 - pg)),
                             orientation_error_rad=orientation_error(q0, qg), n_starts=0,
                             n_converged=1)]

    rng = np.random.default_rng(options.seed)
    scale = max(dist / n, math.pi * radius / 2.0)
    found: list[tuple[float, NDArray[np.float64]]] = []
    n_long = 0
    starts = 0
    for starts in range(1, options.max_starts + 1):
        x0 = np.concatenate([rng.uniform(-math.pi, math.pi, n), rng.normal(0.0, scale, n)])
        try:
            x, res_norm = _levenberg_marquardt(residual, x0, options.tolerance)
        except BudgetExceededError as exc:
            if found:
                break                        # use the solutions found so far
            why = 'max_evaluations used up' if budget.overrun else 'its time used up'
            too_long = (f'; {n_long} solution(s) longer than max_length_m = '
                        f'{options.max_length_m:g} m' if n_long else '')
            raise BudgetExceededError(
                f'pose goal: no polyline of {n} segments reached position {pg.tolist()} '
                f'and the goal orientation within the work budget: {why} after '
                f'{min(budget.used, budget.max_units or budget.used)} residual evaluations '
                f'(max_evaluations = {budget.max_units}), {starts} start(s){too_long}'
            ) from exc
        if res_norm > options.tolerance:
            continue
        total = float(np.sum(np.abs(x[n:])))
        if total > options.max_length_m:
            n_long += 1
            continue
        found.append((total, x))
        if len(found) >= options.n_solutions:
            break
    if not found:
        if n_long:
            raise UnreachableError(
                f'pose goal: every one of {n_long} solutions found is longer than '
                f'max_length_m = {options.max_length_m:g} m')
        raise ConvergenceError(
            f'pose goal: no polyline of {n} segments reached position {pg.tolist()} and the '
            f'goal orientation within tolerance {options.tolerance:g} after {starts} starts')
    found.sort(key=lambda item: item[0])
    out = []
    for _, x in found:
        a = x[:n].copy()
        L = x[n:].copy()
        neg = L < 0.0
        a[neg] += math.pi
        L[neg] = -L[neg]
        a = np.angle(np.exp(1j * a))
        keep = L > options.min_segment_m
        a, L = a[keep], L[keep]
        verts, quats = roll_segments(p0, q0, a, L, radius)
        out.append(PoseSolution(vertices=verts, headings=a, lengths=L, quaternions=quats,
                                position_error_m=float(np.linalg.norm(verts[-1] - pg)),
                                orientation_error_rad=orientation_error(quats[-1], qg),
                                n_starts=starts, n_converged=len(found)))
    return out


def plan_to_pose(start_state: SphereState, goal_xy: ArrayLike, goal_quaternion: ArrayLike,
                 params: SphereParams = SphereParams(), limits: PlanLimits = PlanLimits(),
                 pose_options: PoseGoalOptions = PoseGoalOptions(),
                 options: ReferenceOptions = ReferenceOptions(),
                 planner: GeometricPhasePlanner | None = None,
                 budget: WorkBudget | None = None) -> Trajectory:
    """
    Plan the 3-D reference to a goal position and shell orientation.

    The polyline comes from :func:`pose_goal_candidates` (shortest first); a candidate
    whose reference would pass near the gimbal singularity is skipped (no zigzag: it would
    change the final orientation), and up to 4 multistart rounds with derived seeds are
    tried (deterministic).

    Parameters
    ----------
    start_state : SphereState
        Start (at rest, pendulum hanging; see
        :func:`~ros_sphere_robot.core.reference.plan_polyline`).
    goal_xy : array_like, shape (2,)
        Goal position [m].
    goal_quaternion : array_like, shape (4,)
        Goal shell orientation (x, y, z, w).
    params : SphereParams
        Robot model.
    limits : PlanLimits
        Swing duration limits.
    pose_options : PoseGoalOptions
        Options of the polyline solver.
    options : ReferenceOptions
        Reference options.
    planner : GeometricPhasePlanner, optional
        Planner to reuse.
    budget : WorkBudget, optional
        One budget for the whole goal: every round of the solver spends its residual
        evaluations from it, every candidate planned checks its deadline; default
        ``WorkBudget(pose_options.max_evaluations)``.

    Returns
    -------
    Trajectory
        Ends at rest at the goal position and orientation.

    Raises
    ------
    InvalidInputError
        Malformed goal.
    ConvergenceError
        The polyline solver found no solution.
    UnreachableError
        Every solution found is too long or passes near the gimbal singularity.
    BudgetExceededError
        The budget ran out before a feasible candidate was found.

    """
    if not isinstance(start_state, SphereState):
        raise InvalidInputError(f'start_state must be a SphereState, got {type(start_state)}')
    if planner is None:
        planner = GeometricPhasePlanner(HoopPendulum.from_sphere(params),
                                        shape=options.swing_shape)
    goal_q = unit_quaternion('goal_quaternion', goal_quaternion)
    d_goal = hanging_direction(goal_q)
    c2_goal = math.hypot(float(d_goal[0]), float(d_goal[2]))
    if c2_goal < options.min_gimbal_cos:
        raise UnreachableError(
            f'pose goal: at the goal orientation the hanging pendulum would sit at |cos q2| = '
            f'{c2_goal:.3g} < min_gimbal_cos = {options.min_gimbal_cos:g} (the first shell '
            f'gimbal axis nearly vertical: the gimbal singularity); choose another orientation')
    # a zigzag would change the final orientation: candidates are taken as they are
    no_tack = dataclasses.replace(options, auto_tack=False)
    if budget is None:
        budget = WorkBudget(pose_options.max_evaluations, what='pose goal')
    reasons: list[str] = []
    n_tried = 0
    for attempt in range(_POSE_ATTEMPTS):
        opts = dataclasses.replace(pose_options, seed=(pose_options.seed + 7919 * attempt)
                                   % (2 ** 31 - 1))
        try:
            candidates = pose_goal_candidates(start_state.position, start_state.quaternion,
                                              goal_xy, goal_quaternion, params.shell_radius,
                                              opts, budget)
            for cand in candidates:
                n_tried += 1
                try:
                    return plan_polyline(start_state, cand.vertices[1:], params, limits,
                                         no_tack, planner, budget)
                except UnreachableError as exc:
                    reasons.append(str(exc))
        except BudgetExceededError as exc:
            if not reasons:
                raise
            raise BudgetExceededError(f'{exc}; the {n_tried} polyline(s) found before are '
                                      f'infeasible, first reason: {reasons[0]}') from exc
    raise UnreachableError(f'pose goal: all {n_tried} polyline(s) found are infeasible; '
                           f'first reason: {reasons[0]}')
