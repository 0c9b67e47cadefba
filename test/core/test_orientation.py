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

"""Position + orientation goals by rolling polylines, and their plans (core/orientation.py)."""

import math

import numpy as np
import pytest
# test/core/reference/common.py (pytest puts test/core on the path): shared with those tests
from reference.common import PARAMS, rk4_open_loop, START
from ros_sphere_robot.core import orientation
from ros_sphere_robot.core.budget import BudgetExceededError, WorkBudget
from ros_sphere_robot.core.errors import ConvergenceError, InvalidInputError, UnreachableError
from ros_sphere_robot.core.orientation import (orientation_error, plan_to_pose,
                                               pose_goal_candidates, PoseGoalOptions,
                                               roll_polyline, roll_segments, solve_pose_goal)
from ros_sphere_robot.core.planner import GeometricPhasePlanner, PlanLimits
from ros_sphere_robot.core.reduced import HoopPendulum
from ros_sphere_robot.core.reference import ReferenceOptions
from scipy.spatial.transform import Rotation


def _integrate_rolling(q0, headings, lengths, radius, steps=2000):
    """Independent check: integrate omega = (1/R) z x v with scipy rotations."""
    rot = Rotation.from_quat(q0)
    for a, L in zip(headings, lengths):
        v = np.array([math.cos(a), math.sin(a), 0.0]) * L
        omega = np.cross([0.0, 0.0, 1.0], v) / radius
        step = Rotation.from_rotvec(omega / steps)
        for _ in range(steps):
            rot = step * rot
    return rot.as_quat()


def test_orientation_error_matches_scipy():
    rng = np.random.default_rng(0)
    for _ in range(10):
        a, b = Rotation.random(2, random_state=int(rng.integers(1e9))).as_quat()
        expected = (Rotation.from_quat(b).inv() * Rotation.from_quat(a)).magnitude()
        assert orientation_error(a, b) == pytest.approx(expected, abs=1e-12)
    assert orientation_error([0, 0, 0, 1], [0, 0, math.sin(1e-9), math.cos(1e-9)]) == \
        pytest.approx(2e-9, rel=1e-6), 'small angles must keep full precision'


def test_roll_segments_matches_integration_of_no_spin_rolling():
    rng = np.random.default_rng(1)
    q0 = Rotation.random(random_state=2).as_quat()
    a = rng.uniform(-math.pi, math.pi, 3)
    L = rng.uniform(-1.0, 1.0, 3)
    verts, quats = roll_segments([0.0, 0.0], q0, a, L, 0.15)
    q_int = _integrate_rolling(q0, a, L, 0.15)
    assert orientation_error(quats[-1], q_int) < 1e-12
    np.testing.assert_allclose(verts[-1], [np.sum(L * np.cos(a)), np.sum(L * np.sin(a))])
    assert orientation_error(roll_polyline(q0, verts, 0.15)[-1], quats[-1]) < 1e-12


def test_holonomy_of_a_closed_square_turns_about_vertical():
    """A closed contact loop enclosing area A on the sphere turns the shell by A / R^2 about z."""
    R = 1.0
    s = 0.05  # small square: the spherical area is ~ s^2
    verts = np.array([[0, 0], [s, 0], [s, s], [0, s], [0, 0]], dtype=float)
    q = roll_polyline([0, 0, 0, 1], verts, R)[-1]
    rotvec = Rotation.from_quat(q).as_rotvec()
    assert abs(rotvec[2]) == pytest.approx(s * s / R ** 2, rel=1e-3)
    # the horizontal part is of third order in the side length
    assert np.linalg.norm(rotvec[:2]) < 0.05 * abs(rotvec[2])


@pytest.mark.parametrize('radius', [0.2, 0.1])
def test_random_pose_goals_solved(radius):
    rng = np.random.default_rng(7)
    n_goals = 20
    lengths = []
    for _ in range(n_goals):
        q0 = Rotation.random(random_state=int(rng.integers(1e9))).as_quat()
        pg = rng.uniform(-1.0, 1.0, 2)
        qg = Rotation.random(random_state=int(rng.integers(1e9))).as_quat()
        sol = solve_pose_goal([0.0, 0.0], q0, pg, qg, radius)
        assert sol.position_error_m < 1e-9, 'the polyline must end at the goal position'
        assert sol.orientation_error_rad < 1e-9, 'the rolled orientation must be the goal'
        assert np.all(sol.lengths > 0)
        # independent re-roll of the returned polyline
        q_int = _integrate_rolling(q0, sol.headings, sol.lengths, radius, steps=200)
        assert orientation_error(q_int, qg) < 1e-9
        lengths.append(sol.total_length_m)
    assert np.median(lengths) < 4.0, f'median path length {np.median(lengths):.2f} m'


def test_solver_is_deterministic():
    args = ([0, 0], [0, 0, 0, 1], [0.5, -0.3], Rotation.from_euler('xyz', [1, 2, 3]).as_quat(),
            0.1)
    a = solve_pose_goal(*args)
    b = solve_pose_goal(*args)
    np.testing.assert_array_equal(a.vertices, b.vertices)


def test_already_at_goal_gives_no_segment():
    sol = solve_pose_goal([1, 2], [0, 0, 0, 1], [1, 2], [0, 0, 0, 1], 0.1)
    assert sol.vertices.shape == (1, 2) and sol.lengths.size == 0


def test_spin_in_place_needs_a_loop():
    qg = Rotation.from_euler('z', 90, degrees=True).as_quat()
    sol = solve_pose_goal([0, 0], [0, 0, 0, 1], [0, 0], qg, 0.1)
    assert sol.position_error_m < 1e-9 and sol.orientation_error_rad < 1e-9
    assert sol.total_length_m > 0.1, 'a pure yaw needs a closed loop of finite length'


def test_failures_are_clear(monkeypatch):
    qg = Rotation.from_euler('xyz', [1, 2, 3]).as_quat()
    with pytest.raises(UnreachableError, match='max_length_m'):
        solve_pose_goal([0, 0], [0, 0, 0, 1], [5.0, 0.0], qg, 0.1,
                        PoseGoalOptions(max_length_m=1.0, max_starts=8))
    with monkeypatch.context() as patch:  # no start converges
        patch.setattr(orientation, '_levenberg_marquardt', lambda fun, x0, tol, **kw: (x0, 1.0))
        with pytest.raises(ConvergenceError, match='no polyline'):
            solve_pose_goal([0, 0], [0, 0, 0, 1], [0.5, 0.0], qg, 0.1,
                            PoseGoalOptions(max_starts=2, n_segments=3))
    with pytest.raises(InvalidInputError, match='goal_quaternion'):
        solve_pose_goal([0, 0], [0, 0, 0, 1], [0.5, 0.0], [0, 0, 0, 0], 0.1)
    with pytest.raises(InvalidInputError, match='goal_xy'):
        solve_pose_goal([0, 0], [0, 0, 0, 1], [np.nan, 0.0], qg, 0.1)


def test_a_goal_farther_than_max_length_is_refused_before_any_work():
    """500 m away with max_length_m = 100 m: no polyline is shorter than the straight line."""
    qg = Rotation.from_euler('z', 90, degrees=True).as_quat()
    budget = WorkBudget(10)
    with pytest.raises(UnreachableError, match='500 m away, farther than max_length_m = 100'):
        solve_pose_goal([0, 0], [0, 0, 0, 1], [500.0, 0.0], qg, 0.1, budget=budget)
    assert budget.used == 0, 'refused without a single residual evaluation'


def test_the_solver_stops_within_its_evaluation_budget_and_says_so():
    # 99 m away with a quarter turn: every solution the multistart finds is longer than
    # max_length_m = 100 m; without a budget it spends ~50000 residual evaluations finding out.
    qg = Rotation.from_euler('z', 90, degrees=True).as_quat()
    opts = PoseGoalOptions(max_evaluations=2000)
    budget = WorkBudget(opts.max_evaluations, what='pose goal')
    with pytest.raises(BudgetExceededError, match='max_evaluations used up') as info:
        solve_pose_goal([0, 0], [0, 0, 0, 1], [99.0, 0.0], qg, 0.1, opts, budget)
    assert budget.used == opts.max_evaluations + 1, 'it stops at the first unit refused'
    assert 'max_evaluations = 2000' in str(info.value) and 'start(s)' in str(info.value)
    # the default budget of the options is the same bound (deterministic: same message)
    with pytest.raises(BudgetExceededError) as again:
        solve_pose_goal([0, 0], [0, 0, 0, 1], [99.0, 0.0], qg, 0.1, opts)
    assert str(again.value) == str(info.value), 'the budget is deterministic'


def test_the_solver_stops_at_the_callers_deadline():
    qg = Rotation.from_euler('z', 90, degrees=True).as_quat()
    looks = []

    def deadline():                       # simulated time: 1 ms per look, 50 ms budget
        looks.append(1)
        return len(looks) * 1e-3 > 0.05

    budget = WorkBudget(10 ** 6, deadline, 'pose goal')
    with pytest.raises(BudgetExceededError, match='its time used up'):
        solve_pose_goal([0, 0], [0, 0, 0, 1], [99.0, 0.0], qg, 0.1, budget=budget)
    assert budget.used == 51 and len(looks) == 51


def test_a_budget_used_up_after_solutions_were_found_returns_them():
    qg = Rotation.from_euler('z', 90, degrees=True).as_quat()
    full = pose_goal_candidates([0, 0], [0, 0, 0, 1], [0.3, 0.1], qg, 0.1,
                                PoseGoalOptions(n_solutions=4))
    assert len(full) == 4
    used = WorkBudget()
    pose_goal_candidates([0, 0], [0, 0, 0, 1], [0.3, 0.1], qg, 0.1,
                         PoseGoalOptions(n_solutions=1), used)
    # enough for the first solution, not for four
    cut = pose_goal_candidates([0, 0], [0, 0, 0, 1], [0.3, 0.1], qg, 0.1,
                               PoseGoalOptions(n_solutions=4), WorkBudget(used.used + 5))
    assert 1 <= len(cut) < 4
    assert cut[0].position_error_m < 1e-9 and cut[0].orientation_error_rad < 1e-9


def test_a_quarter_turn_at_the_current_position_plans_a_rollable_loop():
    """The corrective case of a closed-loop pose goal: same position, 90 deg about z."""
    from ros_sphere_robot.core.model import SphereParams, SphereState
    from ros_sphere_robot.core.planner import PlanLimits

    qg = Rotation.from_euler('z', 90, degrees=True).as_quat()
    start = SphereState.at_rest(0.2, 0.1, [0.0, 0.0, 0.0, 1.0])
    traj = plan_to_pose(start, [0.2, 0.1], qg, SphereParams(),
                        PlanLimits(max_swing_rad=0.6, max_duration_s=4.0))
    v = traj.vertices
    np.testing.assert_allclose(v[0], [0.2, 0.1], atol=1e-12)
    np.testing.assert_allclose(v[-1], [0.2, 0.1], atol=1e-9,
                               err_msg='a closed loop back to the start')
    assert len(v) >= 4, 'the shell cannot spin on the spot: the turn needs a loop'
    end_q = roll_polyline([0.0, 0.0, 0.0, 1.0], v, 0.1)[-1]
    assert orientation_error(end_q, qg) < 1e-9, 'the loop turns the shell a quarter turn'


# ----------------------------------------------------------------------------- plan_to_pose
@pytest.fixture(scope='module')
def planner():
    return GeometricPhasePlanner(HoopPendulum.from_sphere(PARAMS))


@pytest.mark.parametrize('seed, shape', [(5, 'beta44'), (11, 'beta44'), (5, 'optimised')])
def test_open_loop_orientation_goal(seed, shape):
    """Position + orientation goal: open loop to <= 1e-5 m and <= 1e-4 rad."""
    rng = np.random.default_rng(seed)
    goal_xy = rng.uniform(-0.8, 0.8, 2)
    goal_q = Rotation.random(random_state=int(rng.integers(1e9))).as_quat()
    traj = plan_to_pose(START, goal_xy, goal_q, PARAMS,
                        options=ReferenceOptions(swing_shape=shape))
    assert {p.shape for p in traj.plans} == {shape}
    end = traj.sample(traj.duration + 1.0)
    assert orientation_error(end.quaternion, goal_q) < 1e-9, 'the plan itself ends at the goal'
    ts, xs = rk4_open_loop(traj, START.to_array(), 2.5e-4)
    assert np.linalg.norm(xs[-1, :2] - goal_xy) <= 1e-5
    assert orientation_error(xs[-1, 2:6], goal_q) <= 1e-4


def test_plan_to_pose_spends_one_budget_over_all_its_rounds(planner):
    qg = Rotation.from_euler('z', 90, degrees=True).as_quat()
    budget = WorkBudget(1500, what='pose goal')
    with pytest.raises(BudgetExceededError, match='max_evaluations used up'):
        plan_to_pose(START, [99.0, 0.0], qg, PARAMS, PlanLimits(), planner=planner,
                     budget=budget)
    assert budget.used == 1501, 'the rounds of new seeds share the budget, not 4 x 1500'
    ok = WorkBudget(1500, what='pose goal')
    traj = plan_to_pose(START, [0.3, 0.2], qg, PARAMS, PlanLimits(), planner=planner,
                        budget=ok)
    assert ok.used <= 1500
    end = traj.sample(traj.duration)
    assert orientation_error(end.quaternion, qg) < 1e-6


def test_plan_to_pose_refuses_a_goal_orientation_at_the_gimbal_singularity(planner):
    """The goal orientation puts the first gimbal axis vertical: no reference ends there."""
    with pytest.raises(UnreachableError, match='gimbal'):
        plan_to_pose(START, [0.3, 0.0], Rotation.from_euler('x', 90, degrees=True).as_quat(),
                     PARAMS, planner=planner)
