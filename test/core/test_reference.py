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

"""3-D references along contact paths (core/reference.py)."""

import math

import numpy as np
import pytest

from ros_sphere_robot.core.budget import BudgetExceededError, WorkBudget
from ros_sphere_robot.core.dynamics import accelerations, CompiledDynamics
from ros_sphere_robot.core.errors import InvalidInputError, PathError, UnreachableError
from ros_sphere_robot.core.model import SphereParams, SphereState
from ros_sphere_robot.core.orientation import orientation_error
from ros_sphere_robot.core.planner import GeometricPhasePlanner, PlanLimits, SWING_SHAPES
from ros_sphere_robot.core.reduced import HoopPendulum
from ros_sphere_robot.core.reference import (plan_polyline, plan_smooth,
                                             plan_to_pose, ReferenceOptions, SampledTrajectory,
                                             SmoothOptions)
from ros_sphere_robot.core.simulation import simulate
from scipy.spatial.transform import Rotation

PARAMS = SphereParams()
START = SphereState.at_rest()
# three segments with turns of 30-60 degrees: away from the gimbal singularity
POLYLINE = np.array([[0.3, 0.1], [0.6, -0.1], [0.9, 0.15]])


@pytest.fixture(scope='module')
def planner():
    return GeometricPhasePlanner(HoopPendulum.from_sphere(PARAMS))


@pytest.fixture(scope='module')
def polyline_traj(planner):
    return plan_polyline(START, POLYLINE, PARAMS, PlanLimits(), planner=planner)


def _rk4_open_loop(traj, x0, dt):
    """
    Apply the feedforward torques open loop to the 3-D model with fixed-step RK4.

    The torque is evaluated at the RK4 stage times (left limit at the end of an interval),
    not held, so the open-loop error converges at fourth order; swing ends lie on the grid.
    """
    model = CompiledDynamics(PARAMS)
    n = int(round(traj.duration / dt))
    ts = np.arange(n + 1) * dt
    tau0 = traj.sample_many(ts[:-1], 'right').tau_ff
    taum = traj.sample_many(ts[:-1] + 0.5 * dt).tau_ff
    tau1 = traj.sample_many(ts[1:], 'left').tau_ff
    x = np.array(x0, dtype=float)
    out = np.empty((n + 1, 13))
    out[0] = x
    for k in range(n):
        k1 = model.derivative(x, tau0[k])
        k2 = model.derivative(x + 0.5 * dt * k1, taum[k])
        k3 = model.derivative(x + 0.5 * dt * k2, taum[k])
        k4 = model.derivative(x + dt * k3, tau1[k])
        x = x + dt / 6.0 * (k1 + 2.0 * k2 + 2.0 * k3 + k4)
        x[2:6] /= np.linalg.norm(x[2:6])
        out[k + 1] = x
    return ts, out


def test_straight_segment_matches_hoop_pendulum(planner):
    """Rolling along the shell's x axis, tau1 is the hoop's motor torque and tau2 = 0."""
    traj = plan_polyline(START, [[0.5, 0.0]], PARAMS, planner=planner)
    ts = np.linspace(0.0, traj.duration, 301)[1:]
    ref = traj.sample_many(ts, 'left')  # at the end: the last value of the swing
    plan = traj._swings[0].plan
    hoop = plan.sample(ts)
    np.testing.assert_allclose(ref.tau_ff[:, 0], hoop.physical_input, atol=1e-12)
    np.testing.assert_allclose(ref.tau_ff[:, 1], 0.0, atol=1e-12)
    np.testing.assert_allclose(ref.q[:, 0], hoop.theta - hoop.phi, atol=1e-12,
                               err_msg='q1 = theta - phi in straight rolling along x')
    np.testing.assert_allclose(ref.position[:, 0], PARAMS.shell_radius * hoop.phi, atol=1e-12)
    assert np.abs(ref.residual).max() < 1e-12


def test_residual_of_shell_equations_vanishes_on_straight_segments(polyline_traj):
    ref = polyline_traj.sample_rate(200.0)
    scale = np.abs(ref.tau_ff).max()
    assert np.abs(ref.residual).max() < 1e-12 * max(scale, 1.0), \
        'straight rolling with the pendulum in the plane of travel is exactly feasible'
    assert np.abs(ref.tau_ff[:, 1]).max() > 1e-3, 'oblique segments need the second motor'


def test_reference_is_consistent_with_the_full_model(polyline_traj):
    """Derivatives are those of the positions, and the model's forward dynamics agree."""
    traj = polyline_traj
    h = 1e-6
    R = PARAMS.shell_radius
    for t in np.linspace(0.01, traj.duration - 0.01, 23):
        a, b, c = (traj.sample(t - h), traj.sample(t), traj.sample(t + h))
        np.testing.assert_allclose((c.q - a.q) / (2 * h), b.q_dot, atol=1e-5)
        np.testing.assert_allclose((c.q_dot - a.q_dot) / (2 * h), b.q_ddot, atol=1e-3)
        np.testing.assert_allclose((c.omega - a.omega) / (2 * h), b.omega_dot, atol=1e-4)
        v = R * np.array([b.omega[1], -b.omega[0]])
        np.testing.assert_allclose((c.position - a.position) / (2 * h), v, atol=1e-7,
                                   err_msg='rolling without slipping')
        # quaternion rate = 0.5 (omega, 0) * quat (omega in floor axes)
        w = np.append(b.omega, 0.0)
        x, y, z, s = b.quaternion
        q_mat = np.array([[s, z, -y, x], [-z, s, x, y], [y, -x, s, z], [-x, -y, -z, s]])
        np.testing.assert_allclose((c.quaternion - a.quaternion) / (2 * h), 0.5 * q_mat @ w,
                                   atol=1e-6)
        acc = accelerations(PARAMS, b.state_array(), b.tau_ff)
        np.testing.assert_allclose(acc, np.concatenate([b.omega_dot, b.q_ddot]), atol=1e-9,
                                   err_msg='tau_ff must produce the planned accelerations')


def test_references_are_continuous_at_segment_boundaries(polyline_traj):
    traj = polyline_traj
    assert traj.n_segments == 3
    for k, tb in enumerate(traj.segment_boundaries):
        left = traj.sample(tb, 'left')
        right = traj.sample(tb, 'right')
        for name in ('position', 'quaternion', 'omega', 'q', 'q_dot'):
            np.testing.assert_allclose(getattr(left, name), getattr(right, name), atol=1e-9,
                                       err_msg=f'{name} must be continuous at t = {tb}')
        np.testing.assert_allclose(right.position, traj.vertices[k], atol=1e-12)
        assert np.abs(right.omega).max() < 1e-9 and np.abs(right.q_dot).max() < 1e-9, \
            'rest at every vertex'
        # one microsecond either side: no jump beyond what the rates allow
        a, b = traj.sample(tb - 1e-6), traj.sample(tb + 1e-6)
        assert np.abs(a.q - b.q).max() < 1e-4 and np.abs(a.position - b.position).max() < 1e-9


def test_rest_is_held_before_start_and_after_end(polyline_traj):
    traj = polyline_traj
    for t, k in ((-1.0, 0), (traj.duration, -1), (traj.duration + 5.0, -1)):
        s = traj.sample(t)
        np.testing.assert_allclose(s.position, traj.vertices[k], atol=1e-12)
        for name in ('omega', 'omega_dot', 'q_dot', 'q_ddot'):
            assert np.abs(getattr(s, name)).max() == 0.0, f'{name} at rest at t = {t}'
        assert np.abs(s.tau_ff).max() < 1e-12, 'a hanging pendulum needs no torque'
    assert traj.sample(-1.0).segment == 0
    assert traj.sample(traj.duration + 1.0).segment == traj.n_segments - 1


@pytest.mark.parametrize('shape', SWING_SHAPES)
def test_open_loop_polyline_reaches_every_vertex(shape):
    """Feedforward torques applied open loop (fine fixed step) reach each vertex to 1e-5 m."""
    traj = plan_polyline(START, POLYLINE, PARAMS, options=ReferenceOptions(swing_shape=shape))
    assert {p.shape for p in traj.plans} == {shape}, 'every swing has the requested shape'
    dt = 2.5e-4
    ts, xs = _rk4_open_loop(traj, START.to_array(), dt)
    idx = np.rint(traj.segment_boundaries / dt).astype(int)
    err = np.linalg.norm(xs[idx, :2] - traj.vertices, axis=1)
    assert err.max() <= 1e-5, f'vertex errors {err}'
    ref = traj.sample_many(ts)
    assert np.abs(xs[:, 9:11] - ref.q).max() < 1e-3


def test_open_loop_single_segment_on_the_zoh_plant():
    """The simulator's zero-order-hold plant, torque held at interval midpoints: 2nd order."""
    traj = plan_polyline(START, [[0.3, 0.2]], PARAMS)
    dt = 5e-4
    n = int(round(traj.duration / dt))
    tab = traj.sample_many((np.arange(n) + 0.5) * dt).tau_ff
    ts, xs = simulate(PARAMS, START, lambda t, x: tab[min(int(round(t / dt)), n - 1)],
                      traj.duration, dt)
    assert np.linalg.norm(xs[-1, :2] - [0.3, 0.2]) <= 1e-5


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
    ts, xs = _rk4_open_loop(traj, START.to_array(), 2.5e-4)
    assert np.linalg.norm(xs[-1, :2] - goal_xy) <= 1e-5
    assert orientation_error(xs[-1, 2:6], goal_q) <= 1e-4


@pytest.mark.parametrize('split', [False, True])
def test_sampled_trajectory_interpolates_the_analytic_reference(polyline_traj, split):
    """
    200 Hz samples rebuild the reference (swing ends on the grid: time quantum 5 ms).

    Uniform grid: the interval before each jump uses lower-order end values; split jumps
    (left and right limits at the same time) reproduce the jumps exactly.
    """
    traj = polyline_traj
    sampled = SampledTrajectory.from_trajectory(traj, 200.0, split_jumps=split)
    tt = np.linspace(-0.5, traj.duration + 0.5, 4001)
    a, b = traj.sample_many(tt), sampled.sample_many(tt)
    assert np.abs(a.position - b.position).max() < 1e-9
    quat_err = max(orientation_error(x, y) for x, y in zip(a.quaternion, b.quaternion))
    assert quat_err < 1e-6
    assert np.abs(a.omega - b.omega).max() < 1e-4
    assert np.abs(a.omega_dot - b.omega_dot).max() < 0.05
    assert np.abs(a.q - b.q).max() < 1e-6
    assert np.abs(a.q_dot - b.q_dot).max() < 1e-3
    assert np.abs(a.q_ddot - b.q_ddot).max() < 0.01
    assert np.abs(a.tau_ff - b.tau_ff).max() < 0.02 * np.abs(a.tau_ff).max(), \
        'torques are interpolated linearly (jumps reproduced exactly)'
    np.testing.assert_array_equal(a.segment[(tt > 0.01) & (tt < traj.duration - 0.01)],
                                  b.segment[(tt > 0.01) & (tt < traj.duration - 0.01)])
    np.testing.assert_allclose(sampled.segment_boundaries, traj.segment_boundaries)
    for k in range(0, tt.size, 97):  # the scalar path used by controllers is the same
        one = sampled.sample(tt[k])
        for name in ('position', 'quaternion', 'omega', 'q', 'q_dot', 'q_ddot', 'tau_ff'):
            np.testing.assert_allclose(getattr(one, name), getattr(b, name)[k], atol=1e-14)
        assert one.segment == b.segment[k]


def test_sampled_trajectory_rejects_bad_arrays(polyline_traj):
    arrays = polyline_traj.sample_rate(200.0)
    with pytest.raises(InvalidInputError, match='increasing'):
        SampledTrajectory(type(arrays)(**{**arrays.__dict__, 't': arrays.t[::-1].copy()}), 0.1)
    bad = arrays.q.copy()
    bad[3, 0] = np.nan
    with pytest.raises(InvalidInputError, match='q must be finite'):
        SampledTrajectory(type(arrays)(**{**arrays.__dict__, 'q': bad}), 0.1)


def test_swing_ends_on_the_time_quantum(polyline_traj):
    ends = polyline_traj.jump_times()
    np.testing.assert_allclose(ends / 0.005, np.rint(ends / 0.005), atol=1e-6)


def test_q1_follows_start_state_turns(planner):
    """The gimbal angles start at the start state's (unwrapped) q."""
    start = SphereState(q=np.array([4 * math.pi, 0.0]))
    traj = plan_polyline(start, [[0.2, 0.1]], PARAMS, planner=planner)
    np.testing.assert_allclose(traj.sample(0.0).q, [4 * math.pi, 0.0], atol=1e-12)


def test_gimbal_singularity_is_refused(planner):
    """Rolling sideways (along the first gimbal axis) for long brings q2 to 90 degrees."""
    with pytest.raises(UnreachableError, match='gimbal'):
        plan_polyline(START, [[0.0, 0.5]], PARAMS, options=ReferenceOptions(auto_tack=False),
                      planner=planner)
    with pytest.raises(UnreachableError, match='gimbal'):
        plan_to_pose(START, [0.3, 0.0], Rotation.from_euler('x', 90, degrees=True).as_quat(),
                     PARAMS, planner=planner)
    upright_axis = SphereState.at_rest(quaternion=Rotation.from_euler('x', 89.5, degrees=True)
                                       .as_quat())
    with pytest.raises(UnreachableError, match='start orientation'):
        plan_polyline(upright_axis, [[0.3, 0.0]], PARAMS, planner=planner)


@pytest.mark.parametrize('tilt_deg', [84.43, 88.0])
def test_a_rest_inside_the_gimbal_margin_escapes_first(planner, tilt_deg):
    """
    A robot at rest with |cos q2| below min_gimbal_cos (a stop left it there) can still go.

    The plan starts with a short escape leg that tilts the gimbal axis away from the vertical
    (to twice the margin), then rolls the path; the reference keeps the gimbal clear and the
    open-loop torques reach every vertex (so the plan is physically exact).
    """
    start = SphereState.at_rest(quaternion=Rotation.from_euler('x', tilt_deg, degrees=True)
                                .as_quat())
    c2_start = abs(math.cos(math.radians(tilt_deg)))
    margin = ReferenceOptions().min_gimbal_cos
    assert c2_start < margin
    traj = plan_polyline(start, [[0.3, 0.0], [0.3, 0.2]], PARAMS, planner=planner)
    escape = float(np.hypot(*(traj.vertices[1] - traj.vertices[0])))
    assert 0.0 < escape < 0.03, f'escape leg of {escape:.4f} m'
    np.testing.assert_allclose(traj.vertices[-2:], [[0.3, 0.0], [0.3, 0.2]], atol=1e-12)
    ref = traj.sample_rate(200.0)
    c2 = np.abs(np.cos(ref.q[:, 1]))
    assert c2.min() >= 0.5 * c2_start - 1e-3
    after = ref.t >= traj.segment_boundaries[1]
    assert c2[after].min() >= margin - 1e-3, 'out of the margin after the escape leg'
    assert np.abs(ref.residual).max() < 1e-12
    # Near the singularity the model is stiffer: RK4 at 2.5e-4 s drifts 2e-5 m open loop
    # from the 88 deg start (4th order: 1e-6 m at half the step).
    dt = 1.25e-4
    ts, xs = _rk4_open_loop(traj, start.to_array(), dt)
    idx = np.rint(traj.segment_boundaries / dt).astype(int)
    err = np.linalg.norm(xs[idx, :2] - traj.vertices, axis=1)
    assert err.max() <= 1e-5, f'vertex errors {err}'


def test_square_is_rolled_by_tacking():
    """
    A 0.5 m square from the identity: its sides along the first gimbal axis are zigzagged.

    Every requested corner is still a vertex, the gimbal keeps its margin, and the open-loop
    torques reach every vertex.
    """
    square = np.array([[0.5, 0.0], [0.5, 0.5], [0.0, 0.5], [0.0, 0.0]])
    traj = plan_polyline(START, square, PARAMS)
    assert traj.n_segments > 4, 'some sides must have been split into zigzag legs'
    for corner in square:
        assert np.min(np.linalg.norm(traj.vertices - corner, axis=1)) < 1e-12
    ref = traj.sample_rate(200.0)
    assert np.abs(np.cos(ref.q[:, 1])).min() >= ReferenceOptions().min_gimbal_cos - 1e-3
    assert np.abs(ref.residual).max() < 1e-12
    dt = 2.5e-4
    ts, xs = _rk4_open_loop(traj, START.to_array(), dt)
    idx = np.rint(traj.segment_boundaries / dt).astype(int)
    err = np.linalg.norm(xs[idx, :2] - traj.vertices, axis=1)
    assert err.max() <= 1e-5, f'vertex errors {err}'


def test_bad_inputs(planner):
    with pytest.raises(PathError, match='finite'):
        plan_polyline(START, [[np.nan, 0.0]], PARAMS, planner=planner)
    with pytest.raises(PathError, match='zero length'):
        plan_polyline(START, [[0.3, 0.0], [0.3, 0.0]], PARAMS, planner=planner)
    with pytest.raises(InvalidInputError, match='start_state'):
        plan_polyline(START.to_array(), [[0.3, 0.0]], PARAMS, planner=planner)
    with pytest.raises(ValueError):
        ReferenceOptions(min_gimbal_cos=2.0)


def test_no_segment_is_rest(planner):
    traj = plan_polyline(START, np.zeros((0, 2)), PARAMS, planner=planner)
    assert traj.duration == 0.0 and traj.n_segments == 0
    s = traj.sample(1.0)
    np.testing.assert_allclose(s.position, [0.0, 0.0])
    assert np.abs(s.omega).max() == 0.0
    arrays = traj.sample_rate(200.0)
    assert len(arrays) == 1 and len(traj.sample_many([])) == 0
    assert SampledTrajectory(arrays, PARAMS.shell_radius).sample(0.3).segment == 0


def test_dwell_at_vertices(planner):
    traj = plan_polyline(START, POLYLINE[:2], PARAMS, options=ReferenceOptions(dwell_s=0.5),
                         planner=planner)
    t_end0 = traj._swings[0].t1
    s = traj.sample(t_end0 + 0.25)
    np.testing.assert_allclose(s.position, POLYLINE[0], atol=1e-12)
    assert np.abs(s.q_ddot).max() == 0.0 and s.segment == 0
    assert traj.segment_boundaries[1] == pytest.approx(t_end0 + 0.5)


def test_smooth_mode_is_approximate(planner):
    """
    Smooth mode: rolls through a rounded corner without stopping; exact only where straight.

    The kinematics are exact (rolling without slip or spin, end at the goal, at rest), the
    residual of the shell equations vanishes on the straight parts and is comparable to the
    drive torque in the corner (THESIS_NOTES Sec. 4: the pendulum cannot supply it).
    """
    goal = np.array([1.3, 0.3])
    smooth = plan_smooth(START, [[0.5, 0.0], [0.9, 0.3], goal], PARAMS, planner=planner,
                         options=SmoothOptions(sample_rate_hz=500.0))
    end = smooth.sample(smooth.duration + 1.0)
    np.testing.assert_allclose(end.position, goal, atol=1e-9)
    A = smooth.arrays
    moving = np.linalg.norm(A.omega, axis=1) > 1e-6
    stops = np.flatnonzero(~moving[1:-1]) + 1
    assert stops.size == 0 or A.t[stops].min() > A.t[moving].max(), 'no stop inside the path'
    v = PARAMS.shell_radius * np.column_stack([A.omega[:, 1], -A.omega[:, 0]])
    np.testing.assert_allclose(np.gradient(A.position, A.t, axis=0)[5:-5], v[5:-5], atol=2e-3)
    assert np.abs(A.omega[:, 2]).max() < 1e-12, 'no spin'
    bounds = smooth.segment_boundaries
    straight = (A.t > 0.05) & (A.t < 0.8 * bounds[1])
    assert np.abs(A.residual[straight]).max() < 1e-3
    assert np.abs(A.residual).max() > 0.2 * np.abs(A.tau_ff).max(), \
        'in the corner the shell needs moments the in-plane pendulum does not give'


def test_start_on_the_other_gimbal_branch(planner):
    """Start at q = (pi, pi), which hangs the pendulum too (cos q2 < 0): stay on that branch."""
    start = SphereState(q=np.array([math.pi, math.pi]))
    traj = plan_polyline(start, [[0.3, 0.1]], PARAMS, planner=planner)
    np.testing.assert_allclose(traj.sample(0.0).q, [math.pi, math.pi], atol=1e-12)
    ref = traj.sample_many(np.linspace(0.0, traj.duration, 101))
    assert np.all(np.cos(ref.q[:, 1]) < 0.0)
    assert np.abs(ref.residual).max() < 1e-12
    for k in (20, 50, 80):
        acc = accelerations(PARAMS, ref.states()[k], ref.tau_ff[k])
        np.testing.assert_allclose(acc, np.concatenate([ref.omega_dot[k], ref.q_ddot[k]]),
                                   atol=1e-9)


def test_scalar_sample_matches_sample_many(planner):
    traj = plan_polyline(START, POLYLINE, PARAMS, options=ReferenceOptions(dwell_s=0.1),
                         planner=planner)
    ts = np.concatenate([np.linspace(-0.2, traj.duration + 0.2, 97), traj.jump_times()])
    for side in ('right', 'left'):
        many = traj.sample_many(ts, side)
        for k, t in enumerate(ts):
            one = traj.sample(t, side)
            for name in ('position', 'quaternion', 'omega', 'omega_dot', 'q', 'q_dot',
                         'q_ddot', 'tau_ff', 'residual'):
                np.testing.assert_allclose(getattr(one, name), getattr(many, name)[k],
                                           atol=1e-13, err_msg=f'{name} at t = {t} ({side})')
            assert one.segment == many.segment[k]


def _looks(n_ok):
    """Return a deadline on simulated time: up after ``n_ok`` looks (load-free)."""
    looks = []

    def deadline():
        looks.append(1)
        return len(looks) > n_ok
    return deadline, looks


def test_plan_polyline_stops_at_its_deadline_and_says_how_far_it_got(planner):
    # 1000 vertices along +x (no tacking): about 2 s of planning on this machine; the
    # deadline comes after 10 segments.
    k = np.arange(1, 1001)
    line = np.stack([0.3 * k, 0.0 * k], axis=1)
    deadline, looks = _looks(10)
    budget = WorkBudget(deadline=deadline, what='planning_budget_s = 1 s')
    with pytest.raises(BudgetExceededError,
                       match=r'planning_budget_s = 1 s: time budget used up: 10 of 1000 '
                             r'segment\(s\) planned'):
        plan_polyline(START, line, PARAMS, PlanLimits(), planner=planner, budget=budget)
    assert len(looks) == 11, 'one look per segment, none after the refusal'
    # the same path within budget plans every segment (the budget changes nothing else)
    deadline, _ = _looks(3)
    traj = plan_polyline(START, line[:3], PARAMS, PlanLimits(), planner=planner,
                         budget=WorkBudget(deadline=deadline))
    assert traj.n_segments == 3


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


def test_every_swing_end_is_a_rest_point(planner):
    """A long segment split into swings of at most max_duration_s rests between them."""
    limits = PlanLimits(max_swing_rad=0.6, max_duration_s=4.0)
    traj = plan_polyline(START, [[5.0, 0.0]], PARAMS, limits, planner=planner)
    assert traj.n_segments == 1 and traj.n_swings >= 2
    rest = traj.rest_times()
    assert len(rest) == traj.n_swings + 1 and rest[0] == 0.0 and rest[-1] == traj.duration
    assert np.max(np.diff(rest)) <= 4.0 + 1e-9, 'no rest point is more than a swing away'
    for t in rest:
        s = traj.sample(t)
        assert np.linalg.norm(s.omega) < 1e-9 and np.linalg.norm(s.q_dot) < 1e-9, (
            f'at rest at t = {t}: the shell still and the pendulum hanging still')
