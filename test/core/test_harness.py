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

"""Closed-loop tests of core/harness.py: tracking, perturbation scenarios, bounded states."""

import math

import numpy as np
import pytest

from ros_sphere_robot.core.controller import ControllerParams
from ros_sphere_robot.core.errors import ParameterError
from ros_sphere_robot.core.harness import ClosedLoop, run_closed_loop
from ros_sphere_robot.core.kinematics import orientation_error
from ros_sphere_robot.core.model import QUAT, SphereParams, SphereState
from ros_sphere_robot.core.orientation import plan_to_pose
from ros_sphere_robot.core.perturbations import Perturbations
from ros_sphere_robot.core.planner import PlanLimits
from ros_sphere_robot.core.reference import plan_polyline
from ros_sphere_robot.tools.fat_scenarios import (PATH_VERTICES, run_scenario,
                                                  scenario_trajectory, SCENARIOS)

PERTURBED = [s for s in SCENARIOS if s.name != 'nominal']
NOMINAL = next(s for s in SCENARIOS if s.name == 'nominal')


@pytest.fixture(scope='module')
def trajectory():
    return scenario_trajectory()


@pytest.fixture(scope='module')
def runs(trajectory):
    """Every scenario with and without adaptation (shared by the scenario tests)."""
    out = {}
    for sc in SCENARIOS:
        for adaptive in (False, True):
            out[sc.name, adaptive] = run_scenario(sc, adaptive, trajectory)
    return out


def test_path_is_two_metres(trajectory):
    pts = np.vstack([[0.0, 0.0], np.array(PATH_VERTICES)])
    assert np.sum(np.hypot(*np.diff(pts, axis=0).T)) == pytest.approx(2.0)
    np.testing.assert_allclose(trajectory.sample(trajectory.duration + 1.0).position,
                               PATH_VERTICES[-1], atol=1e-12)


@pytest.mark.parametrize('adaptive', [True, False])
def test_nominal_polyline_ends_at_rest_within_a_millimetre(runs, adaptive):
    res, m = runs['nominal', adaptive]
    goal = np.array(PATH_VERTICES[-1])
    final = np.hypot(*(res.state[-1, 0:2] - goal))
    assert final < 1e-3, f'final distance to the goal {final * 1e3:.3f} mm (limit 1 mm)'
    assert m.final_speed < 1e-3, f'not at rest: speed {m.final_speed:.2e} m/s'
    assert m.rms_tracking_error < 5e-3, 'nominal tracking error RMS above 5 mm'
    assert m.saturated_fraction == 0.0


@pytest.mark.parametrize('scenario', PERTURBED, ids=[s.name for s in PERTURBED])
def test_adaptive_controller_compensates_the_perturbation(runs, scenario):
    """
    Under every perturbation FAT ends within 1 cm with at most half the non-adaptive RMS.

    Except measurement noise, which no disturbance estimate can cancel (zero-mean and
    broadband, docs/control.md): there FAT must not track worse than the same law without
    it. (Before the controller computed its law for the middle of the torque's hold, FAT
    halved the RMS under noise too, by removing the nominal sampling error the non-adaptive
    law still had.)
    """
    _, m_fat = runs[scenario.name, True]
    _, m_pd = runs[scenario.name, False]
    assert m_fat.final_position_error < 1e-2, (
        f'{scenario.title}: adaptive final error {m_fat.final_position_error * 1e3:.2f} mm '
        f'(limit 10 mm)')
    share = 1.0 if scenario.name == 'noise' else 0.5
    assert m_fat.rms_tracking_error <= share * m_pd.rms_tracking_error, (
        f'{scenario.title}: adaptive RMS {m_fat.rms_tracking_error * 1e3:.2f} mm is not at '
        f'most {share:g} times the non-adaptive {m_pd.rms_tracking_error * 1e3:.2f} mm')


@pytest.mark.parametrize('scenario', SCENARIOS, ids=[s.name for s in SCENARIOS])
def test_weights_and_pendulum_states_stay_bounded(runs, scenario):
    # The pendulum is the controlled virtual input here (no unstable zero dynamics); its angle
    # from the vertical, its rates and the FAT weights must stay bounded.
    res, m = runs[scenario.name, True]
    bound = ControllerParams().fat_weight_bound
    assert m.max_weight_norm < bound, 'FAT weights reached the projection bound'
    assert m.max_lean < math.radians(80.0), f'pendulum swung to {math.degrees(m.max_lean):.0f} deg'
    assert m.max_q_dot < 20.0, f'gimbal rate {m.max_q_dot:.1f} rad/s'
    assert np.all(np.isfinite(res.state))
    # The spin about the vertical is not controllable by the pendulum (no vertical moment at
    # rest); it stays bounded and the adaptive controller does not make it worse (the
    # disturbance torque spins the rolling shell up to ~1.9 rad/s under either controller).
    spin = np.max(np.abs(res.state[:, 8]))
    spin_pd = np.max(np.abs(runs[scenario.name, False][0].state[:, 8]))
    assert spin < max(0.5, 1.1 * spin_pd), f'spin {spin:.2f} rad/s vs {spin_pd:.2f} without FAT'
    # at rest at the end (unless the disturbance or the noise persists): gimbal rates ~ 0
    if scenario.name not in ('disturbance', 'noise'):
        assert np.max(np.abs(res.state[-1, 11:13])) < 0.05


def test_regulation_from_an_offset_start():
    traj = plan_polyline(SphereState.at_rest(), np.zeros((0, 2)))
    x0 = SphereState.at_rest(x=0.05, y=-0.03).to_array()
    res = run_closed_loop(traj, SphereParams(), t_end=6.0, initial_state=x0)
    assert res.tracking_error[0] == pytest.approx(math.hypot(0.05, 0.03))
    assert res.tracking_error[-1] < 1e-3, 'did not return to the reference within 6 s'
    assert np.max(res.lean) < 1.0


def test_runs_are_deterministic_and_seeded(trajectory):
    noise = next(s for s in SCENARIOS if s.name == 'noise')
    a, _ = run_scenario(noise, True, trajectory, seed=3, settle_s=0.0)
    b, _ = run_scenario(noise, True, trajectory, seed=3, settle_s=0.0)
    c, _ = run_scenario(noise, True, trajectory, seed=4, settle_s=0.0)
    np.testing.assert_array_equal(a.state, b.state)
    np.testing.assert_array_equal(a.torque, b.torque)
    assert not np.array_equal(a.measured, c.measured), 'the seed must change the noise'


def test_rates_and_incremental_stepping(trajectory):
    loop = ClosedLoop(trajectory, SphereParams(), controller_rate_hz=200.0,
                      plant_rate_hz=1000.0)
    assert loop.substeps == 5
    first = [loop.step() for _ in range(3)]
    assert [f[0] for f in first] == pytest.approx([0.0, 0.005, 0.01])
    res = loop.run(0.1)
    np.testing.assert_allclose(np.diff(res.t), 0.005)
    assert res.t[0] == pytest.approx(0.015) and res.t[-1] == pytest.approx(0.1)
    loop.reset()
    again = loop.step()
    np.testing.assert_array_equal(again[3], first[0][3])
    with pytest.raises(ParameterError):
        ClosedLoop(trajectory, SphereParams(), controller_rate_hz=300.0, plant_rate_hz=1000.0)


def test_model_params_override_the_controller_model(trajectory):
    # A controller that believes the plant is 20 % heavier (without adaptation) tracks worse
    # than one with the right model: model_params really reaches the controller.
    right = run_closed_loop(trajectory, SphereParams(), None, Perturbations(),
                            ControllerParams(adaptive=False), t_end=2.0)
    wrong = run_closed_loop(trajectory, SphereParams(), SphereParams().scaled(1.2, 1.2),
                            Perturbations(), ControllerParams(adaptive=False), t_end=2.0)
    assert wrong.metrics(0.1).rms_tracking_error > 2.0 * right.metrics(0.1).rms_tracking_error


def test_residual_feedforward_absorbs_a_slow_inexact_curve():
    # plan_smooth rolls through a rounded corner: the reference has a shell residual (a roll
    # moment the in-plane pendulum does not supply). Feeding -H_oo^-1 r forward as a known
    # disturbance lets the pendulum pre-lean sideways: at 0.3 m/s the RMS error drops >= 4x.
    from ros_sphere_robot.core.planner import PlanLimits
    from ros_sphere_robot.core.reference import plan_smooth
    traj = plan_smooth(SphereState.at_rest(), np.array(PATH_VERTICES), SphereParams(),
                       PlanLimits(max_speed_mps=0.3))
    off = run_closed_loop(traj, SphereParams(), settle_s=1.0,
                          controller_params=ControllerParams(residual_feedforward=False))
    on = run_closed_loop(traj, SphereParams(), settle_s=1.0,
                         controller_params=ControllerParams(residual_feedforward=True))
    rms_off = off.metrics(0.1).rms_tracking_error
    rms_on = on.metrics(0.1).rms_tracking_error
    assert rms_on < 0.25 * rms_off, (f'RMS {rms_on * 1e3:.1f} mm with vs '
                                     f'{rms_off * 1e3:.1f} mm without')


def test_lean_barrier_holds_the_pendulum_below_the_lean_command_limit():
    """A plan that leans 65 deg, tracked with a 0.5 rad lean limit: the barrier caps the lean."""
    p = SphereParams()
    traj = plan_polyline(SphereState.at_rest(), [[1.0, 0.0]], p, PlanLimits(max_swing_rad=1.2))
    free = run_closed_loop(traj, p, settle_s=1.0)
    capped = run_closed_loop(traj, p, controller_params=ControllerParams(lean_command_limit=0.5),
                             settle_s=1.0)
    assert np.max(free.lean) > 1.0, 'without the limit the tracked plan leans past 57 deg'
    assert np.max(capped.lean) <= 0.5 + 0.01, (
        f'lean {np.max(capped.lean):.3f} rad past the 0.5 rad limit')
    end = capped.state[-1, :2]
    assert np.linalg.norm(end - [1.0, 0.0]) < 0.02, 'and the robot still gets there, slower'


def test_the_hold_midpoint_law_keeps_the_rolled_attitude_closer_to_the_plan():
    """
    The zero-order hold's lag, removed by ``hold_midpoint``, shows in the shell's attitude.

    A pose plan's final attitude integrates every lateral millimetre of tracking deviation
    (1/R = 10 rad/m). On the same 5 seeded random pose plans (0.2-0.6 m, any attitude; the
    shipped swing limits; plant = model), the worst final attitude error of the law computed
    for the middle of the hold interval is under a third of that of the law computed for its
    start, and the worst tracking error is smaller.
    """
    params = SphereParams()
    limits = PlanLimits(max_swing_rad=0.2, max_swing_rate_rad_s=2.0, max_duration_s=4.0)
    rng = np.random.default_rng(2026)
    worst = {True: [0.0, 0.0], False: [0.0, 0.0]}
    for _ in range(5):
        r, heading = rng.uniform(0.2, 0.6), rng.uniform(-math.pi, math.pi)
        goal_q = rng.normal(size=4)
        goal_q /= np.linalg.norm(goal_q)
        traj = plan_to_pose(SphereState(), [r * math.cos(heading), r * math.sin(heading)],
                            goal_q, params, limits)
        for midpoint in (True, False):
            res = run_closed_loop(traj, params, controller_params=ControllerParams(
                hold_midpoint=midpoint), settle_s=4.0)
            w = worst[midpoint]
            w[0] = max(w[0], orientation_error(res.state[-1, QUAT], goal_q))
            w[1] = max(w[1], res.metrics(params.shell_radius).max_tracking_error)
    print(f'worst attitude error: midpoint {worst[True][0]:.4f} rad, start of hold '
          f'{worst[False][0]:.4f} rad; worst tracking error {worst[True][1] * 1e3:.2f} mm, '
          f'{worst[False][1] * 1e3:.2f} mm')
    assert worst[True][0] < worst[False][0] / 3.0, worst
    assert worst[True][1] < worst[False][1], worst
