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
The continuous mode (core/reference/continuous.py): physics checks of its references.

The reference must be a motion of the full 3-D model: its shell rows hold (residual), its
feedforward torques reproduce it open loop, the lean is the bounded (two-sided) solution of
the contact-point balance with its pre-actuation, the gimbal stays clear of its singularity
through the turns without any spin, and the limits are kept by slowing down or refused.
"""

import math

import numpy as np
import pytest

from ros_sphere_robot.core.errors import InvalidInputError, PathError, UnreachableError
from ros_sphere_robot.core.kinematics import quats_to_matrices
from ros_sphere_robot.core.model import SphereParams, SphereState
from ros_sphere_robot.core.planner import PlanLimits
from ros_sphere_robot.core.reference import (ContinuousOptions, ContinuousTrajectory,
                                             plan_continuous, ReferenceOptions)
from ros_sphere_robot.core.reference.continuous import lean_inversion
from ros_sphere_robot.tools.continuous_report import open_loop_errors
from ros_sphere_robot.tools.curve_paths import PATHS, quarter_circle_line

PARAMS = SphereParams()
START = SphereState.at_rest()
# the shipped configuration's limits (config/trajectory_generator.yaml)
LIMITS = PlanLimits(max_swing_rad=0.2, max_swing_rate_rad_s=2.0, min_duration_s=0.2,
                    max_duration_s=4.0)
GIMBAL = ReferenceOptions(max_gimbal_rate_rad_s=24.0)


@pytest.fixture(scope='module')
def plans():
    return {name: plan_continuous(START, make(), PARAMS, LIMITS, reference=GIMBAL)
            for name, make in PATHS.items()}


def test_the_reference_is_a_motion_of_the_full_model(plans):
    """The shell rows of the 3-D model hold along the reference: no moment asked of nothing."""
    for name, traj in plans.items():
        A = traj.arrays
        drive = float(np.abs(A.tau_ff).max())
        residual = float(np.abs(A.residual).max())
        assert residual < 1e-6 * max(drive, 1.0), \
            f'{name}: residual {residual:.2g} N m against {drive:.3f} N m of torque'
        assert traj.info.max_residual_nm == pytest.approx(residual)


def test_the_feedforward_alone_reproduces_the_planned_motion(plans):
    """
    Open loop, the feedforward torques roll the 3-D model along the plan.

    The approximate smooth mode ends 0.84-0.91 m off its 0.9 m path open loop; this mode's
    plans are consistent, so only the time discretisation separates the two motions.
    """
    traj = plans['quarter_circle_line']
    worst, final = open_loop_errors(traj, PARAMS)     # RK4 at 1 kHz, torque at stage times
    assert worst < 2e-4, f'open-loop position error {worst:.3g} m'
    assert final < 2e-4, 'the feedforward alone ends at the goal'


def test_the_lean_is_the_bounded_solution_of_the_linearised_balance():
    """
    A small acceleration pulse: the lean is the two-sided convolution of the linear model.

    ``(m_p R l - J_p) lam'' - m_p g l lam = -(J_c / R - m_p l) a`` has the bounded solution
    ``lam = K / (2 w0) int exp(-w0 |t - s|) a(s) ds``; it starts before the pulse (the
    non-minimum-phase pre-actuation) and leans toward the acceleration.
    """
    h = 1e-3
    t = np.arange(0.0, 3.0, h)
    pulse = 1e-3 * np.exp(-((t - 1.5) / 0.1) ** 2)
    accel = np.column_stack([pulse, -0.5 * pulse])
    lam = lean_inversion(accel, h, PARAMS)
    hp = PARAMS.hoop()
    c2 = hp.m_p * hp.R * hp.l - hp.J_p
    w0 = math.sqrt(hp.m_p * hp.g * hp.l / c2)
    K = (hp.J_c / hp.R - hp.m_p * hp.l) / c2
    kernel = np.exp(-w0 * np.abs(t[:, None] - t[None, :]))
    expected = (K / (2.0 * w0)) * h * kernel @ accel
    np.testing.assert_allclose(lam, expected, atol=2e-3 * np.abs(expected).max())
    before = t < 1.5 - 0.3
    assert np.abs(lam[before]).max() > 1e-3 * np.abs(lam).max(), 'the lean starts first'
    # held for a second, the acceleration is balanced by the quasi-static lean
    plateau = 1e-3 * 0.5 * (np.tanh((t - 1.0) / 0.05) - np.tanh((t - 2.0) / 0.05))
    lam = lean_inversion(np.column_stack([plateau, 0.0 * t]), h, PARAMS)
    quasi_static = (hp.J_c / hp.R - hp.m_p * hp.l) / (hp.m_p * hp.g * hp.l)
    assert lam[t.searchsorted(1.5), 0] == pytest.approx(quasi_static * 1e-3, rel=1e-3)


def test_in_the_turn_the_pendulum_leans_to_the_inside():
    """On the circle, the lean toward the centre balances the centripetal acceleration."""
    traj = plan_continuous(START, quarter_circle_line(), PARAMS, LIMITS, reference=GIMBAL)
    A = traj.arrays
    centre = np.array([0.0, 0.5])
    # the steady middle of the arc (its ends blend into the straight parts, and there the
    # lean, a two-sided filter of the acceleration with 1 / w0 = 0.07 s, leads and lags it)
    polar = np.degrees(np.arctan2(A.position[:, 1] - 0.5, A.position[:, 0]))
    on_arc = (polar > -60.0) & (polar < -30.0) & (A.position[:, 0] > 0.0)
    assert on_arc.sum() > 50
    d = quats_to_matrices(A.quaternion[on_arc])
    # the pendulum axis in floor axes from the gimbal angles
    q1, q2 = A.q[on_arc, 0], A.q[on_arc, 1]
    body = np.column_stack([-np.sin(q1) * np.cos(q2), np.sin(q2), -np.cos(q1) * np.cos(q2)])
    axis = np.einsum('nij,nj->ni', d, body)
    inward = centre - A.position[on_arc]
    inward /= np.linalg.norm(inward, axis=1, keepdims=True)
    lean_in = np.einsum('ij,ij->i', axis[:, :2], inward)
    speed = np.hypot(*A.omega[on_arc, :2].T) * PARAMS.shell_radius
    hp = PARAMS.hoop()
    quasi_static = (hp.J_c / hp.R - hp.m_p * hp.l) / (hp.m_p * hp.g * hp.l)
    assert np.all(lean_in > 0.0), 'the pendulum leans into the turn'
    np.testing.assert_allclose(lean_in, quasi_static * speed ** 2 / 0.5, rtol=0.1)


def test_the_axle_follows_the_heading_through_a_turn_without_spin(plans):
    """
    Rolling without spin, the gimbal's first axis turns with the heading (tilted by atan R k).

    After the quarter turn the shell's axle (its y axis) has turned with the path by about
    90 deg, though the spin stayed tiny, and |q2| stayed within 2 atan(R / r) plus the lean.
    """
    traj = plans['quarter_circle_line']
    A = traj.arrays
    heading_rate = np.hypot(*A.omega[:, :2].T).max() * PARAMS.shell_radius / 0.5
    assert np.abs(A.omega[:, 2]).max() < 0.05 * heading_rate, 'the shell hardly spins'
    e1_end = quats_to_matrices(A.quaternion[-1])[:, 1]
    heading_axle = math.degrees(math.atan2(e1_end[1], e1_end[0]))
    # the final heading is +y, its rolling axis -x: the axle points near -x (or +x)
    assert min(abs(abs(heading_axle) - 180.0), abs(heading_axle)) < 25.0, heading_axle
    bound = 2.0 * math.atan(PARAMS.shell_radius / 0.5) + traj.info.max_lean_rad + 0.05
    assert np.abs(A.q[:, 1]).max() < bound
    for name, plan in plans.items():
        assert plan.info.min_gimbal_cos >= GIMBAL.min_gimbal_cos, name


def test_the_plans_never_stop_and_keep_their_limits(plans):
    for name, traj in plans.items():
        info = traj.info
        A = traj.arrays
        assert info.min_speed_mps > 0.1, f'{name} slows to {info.min_speed_mps} m/s'
        assert info.max_lean_rad <= LIMITS.max_swing_rad
        assert np.abs(A.q_dot).max() <= GIMBAL.max_gimbal_rate_rad_s
        # (within the time law's arc-length rescaling, 1e-5 here)
        assert np.hypot(*A.omega[:, :2].T).max() * PARAMS.shell_radius \
            <= ContinuousOptions().max_speed_mps * (1.0 + 1e-4)
        np.testing.assert_allclose(A.position[-1], PATHS[name]()[-1], atol=1e-9)
        # at rest, but for the spin the vertical balance leaves (no moment can undo it)
        assert np.linalg.norm(A.omega[-1, :2]) < 1e-9 and abs(A.omega[-1, 2]) < 1e-4
        assert np.abs(A.q_dot[-1]).max() < 1e-3
        assert isinstance(traj, ContinuousTrajectory)
        np.testing.assert_allclose(traj.rest_times(), [0.0, traj.duration])
        assert traj.n_segments == len(PATHS[name]())
        assert np.all(np.diff(A.segment) >= 0) and np.all(np.diff(traj.segment_boundaries) >= 0)


def test_a_tighter_lean_limit_slows_the_plan_down():
    fast = plan_continuous(START, quarter_circle_line(), PARAMS, LIMITS, reference=GIMBAL)
    tight = PlanLimits(max_swing_rad=0.06)
    slow = plan_continuous(START, quarter_circle_line(), PARAMS, tight, reference=GIMBAL)
    assert slow.info.slowdowns >= 1 and slow.info.max_lean_rad <= 0.06
    assert slow.info.motion_s > fast.info.motion_s
    with pytest.raises(UnreachableError, match='lean'):
        plan_continuous(START, quarter_circle_line(), PARAMS, PlanLimits(max_swing_rad=0.01),
                        ContinuousOptions(slowdown_tries=1), GIMBAL)


def test_a_curve_tighter_than_the_minimum_radius_is_refused():
    corner = np.vstack([np.column_stack([np.linspace(0.01, 0.5, 50), np.zeros(50)]),
                        np.column_stack([np.full(50, 0.5), np.linspace(0.01, 0.5, 50)])])
    with pytest.raises(PathError, match='min_turn_radius_m'):
        plan_continuous(START, corner, PARAMS, LIMITS, reference=GIMBAL)


def test_a_path_along_the_shell_axle_is_refused_for_the_gimbal():
    """Rolling about the pendulum's swing axis tips the gimbal into its singularity."""
    along = np.column_stack([np.zeros(60), np.linspace(0.01, 0.6, 60)])
    with pytest.raises(UnreachableError, match='gimbal'):
        plan_continuous(START, along, PARAMS, LIMITS, reference=GIMBAL)


@pytest.mark.parametrize('vertices', [[], [[0.1, math.nan]], [[1.0, 2.0, 3.0]]])
def test_malformed_paths_are_refused(vertices):
    with pytest.raises(PathError):
        plan_continuous(START, vertices, PARAMS, LIMITS)


def test_the_start_must_be_a_state():
    with pytest.raises(InvalidInputError):
        plan_continuous(np.zeros(13), [[0.5, 0.0]], PARAMS, LIMITS)
