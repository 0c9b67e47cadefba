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

"""Polylines rolled with rest at the vertices (core/reference/polyline.py)."""

import math

import numpy as np
import pytest

from ros_sphere_robot.core.budget import BudgetExceededError, WorkBudget
from ros_sphere_robot.core.errors import InvalidInputError, PathError, UnreachableError
from ros_sphere_robot.core.model import SphereState
from ros_sphere_robot.core.planner import PlanLimits, SWING_SHAPES
from ros_sphere_robot.core.reference import (plan_polyline, ReferenceOptions,
                                             SampledTrajectory)
from ros_sphere_robot.core.simulation import simulate
from scipy.spatial.transform import Rotation

from .common import PARAMS, POLYLINE, rk4_open_loop, START


@pytest.mark.parametrize('shape', SWING_SHAPES)
def test_open_loop_polyline_reaches_every_vertex(shape):
    """Feedforward torques applied open loop (fine fixed step) reach each vertex to 1e-5 m."""
    traj = plan_polyline(START, POLYLINE, PARAMS, options=ReferenceOptions(swing_shape=shape))
    assert {p.shape for p in traj.plans} == {shape}, 'every swing has the requested shape'
    dt = 2.5e-4
    ts, xs = rk4_open_loop(traj, START.to_array(), dt)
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


def test_swing_ends_on_the_time_quantum(polyline_traj):
    ends = polyline_traj.jump_times()
    np.testing.assert_allclose(ends / 0.005, np.rint(ends / 0.005), atol=1e-6)


def test_gimbal_singularity_is_refused(planner):
    """Rolling sideways (along the first gimbal axis) for long brings q2 to 90 degrees."""
    with pytest.raises(UnreachableError, match='gimbal'):
        plan_polyline(START, [[0.0, 0.5]], PARAMS, options=ReferenceOptions(auto_tack=False),
                      planner=planner)
    # (a pose goal whose orientation is at the singularity: test/core/test_orientation.py)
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
    ts, xs = rk4_open_loop(traj, start.to_array(), dt)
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
    ts, xs = rk4_open_loop(traj, START.to_array(), dt)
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
