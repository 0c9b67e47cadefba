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


"""Braking reference of core/braking.py: consistency, and the safe stop in closed loop."""

import math

import numpy as np
import pytest

from ros_sphere_robot.core.braking import (BrakeLimits, plan_brake, steady_deceleration,
                                           steady_lean)
from ros_sphere_robot.core.controller import ControllerParams, FatTrackingController
from ros_sphere_robot.core.kinematics import centre_velocity, pendulum_axis
from ros_sphere_robot.core.model import SphereParams, SphereState
from ros_sphere_robot.core.monitoring import tracking_sample
from ros_sphere_robot.core.planner import PlanLimits
from ros_sphere_robot.core.reference import plan_polyline
from ros_sphere_robot.core.simulation import SpherePlant
from ros_sphere_robot.core.supervisor import stop_controller_params

P = SphereParams()
LIMITS = BrakeLimits()
PEAK_SPEED_T = 0.9375   # s: the 1 m swing's peak speed (1.19 m/s, pendulum through vertical)
ACCELERATING_T = 0.6    # s: first half of the swing, pendulum leaning 1.06 rad
DECELERATING_T = 1.3    # s: second half, leaning 1.11 rad the other way


@pytest.fixture(scope='module')
def plan():
    """Return the default 1 m polyline swing (PlanLimits defaults: peak lean 65 deg)."""
    return plan_polyline(SphereState.at_rest(), [[1.0, 0.0]], P, PlanLimits())


def _brake_run(plan, t_switch, stop_rate_hz, adaptive_rule=True, settle_s=5.0):
    """
    Track the plan at 200 Hz to t_switch, then brake from the true state at stop_rate_hz.

    The plant integrates with 1 ms RK4 substeps throughout. Returns the start state, the brake
    and per-period histories after the switch: time, speed, lean, |tau|, pendulum rate.
    """
    plant = SpherePlant(P, dt=1e-3)
    plant.reset(plan.sample(0.0).state_array())
    ctrl = FatTrackingController(ControllerParams())
    t, dt = 0.0, 0.005
    while t < t_switch - 1e-9:
        tau, _ = ctrl.update(t, dt, plant.measure(), plan.sample(t))
        plant.step(t, dt, tau)
        t += dt
    x0 = plant.state
    brake = plan_brake(x0, P, LIMITS)
    stopper = (FatTrackingController(stop_controller_params(ctrl.params, stop_rate_hz))
               if adaptive_rule else ctrl)
    dt = 1.0 / stop_rate_hz
    t0 = t
    hist = []
    while t < t0 + brake.rest_time + settle_s:
        ref = brake.sample(t - t0)
        tau, diag = stopper.update(t, dt, plant.measure(), ref)
        plant.step(t, dt, tau)
        t += dt
        tr = tracking_sample(plant.state, diag.position_error_norm, diag.saturated,
                             P.shell_radius)
        hist.append((t - t0, tr.speed_mps, tr.lean_rad, float(np.max(np.abs(tau))),
                     tr.pendulum_rate_rad_s))
    return x0, brake, np.array(hist), plant.state


def _rest_time(h, speed=0.01, rate=0.05):
    """First time after which speed and pendulum rate stay below the rest thresholds [s]."""
    moving = np.nonzero((h[:, 1] >= speed) | (h[:, 4] >= rate))[0]
    if moving.size == 0:
        return 0.0
    return math.inf if moving[-1] + 1 >= len(h) else float(h[moving[-1] + 1, 0])


def test_steady_lean_matches_the_hoop_pendulum():
    lean, torque = steady_lean(P, LIMITS.max_deceleration_mps2)
    assert steady_deceleration(P, lean) == pytest.approx(LIMITS.max_deceleration_mps2,
                                                         rel=1e-9)
    hoop = P.hoop()
    a_lin = hoop.m_p * hoop.l * hoop.g / (hoop.J_c - hoop.m_p * hoop.R * hoop.l) * hoop.R
    assert steady_deceleration(P, 1e-4) == pytest.approx(a_lin * 1e-4, rel=1e-6), (
        'small leans: the linear hoop model R |a| theta')
    # the defaults ask for well under the lean barrier and the torque limit
    assert lean < 0.5 * ControllerParams().lean_command_limit
    assert torque < 0.25 * ControllerParams().torque_limit
    assert LIMITS.max_deceleration_mps2 < 0.6 * steady_deceleration(P, 0.5 * math.pi), (
        'the default deceleration must leave a margin on what a horizontal pendulum gives')


@pytest.mark.parametrize('t_start', [ACCELERATING_T, PEAK_SPEED_T, DECELERATING_T])
def test_brake_starts_at_the_measured_state_and_ends_hanging_at_rest(plan, t_start):
    x = plan.sample(t_start).state_array()
    brake = plan_brake(x, P, LIMITS)
    s0 = brake.sample(0.0)
    np.testing.assert_allclose(s0.position, x[0:2], atol=1e-12)
    np.testing.assert_allclose(s0.omega[:2], x[6:8], atol=1e-9)
    np.testing.assert_allclose(pendulum_axis(s0.quaternion, s0.q), pendulum_axis(x[2:6], x[9:11]),
                               atol=1e-9)
    np.testing.assert_allclose(s0.q_dot, x[11:13], atol=1e-8,
                               err_msg='the lean rate (hence q_dot) of the start is measured')
    assert brake.settled
    end = brake.sample(brake.duration + 1.0)
    np.testing.assert_allclose(end.omega, 0.0, atol=1e-4)
    np.testing.assert_allclose(end.q_dot, 0.0, atol=1e-3)
    np.testing.assert_allclose(pendulum_axis(end.quaternion, end.q), [0, 0, -1], atol=1e-4)
    np.testing.assert_allclose(end.position, brake.stop_position, atol=1e-12)


def test_brake_reference_obeys_rolling_and_gimbal_kinematics(plan):
    brake = plan_brake(plan.sample(PEAK_SPEED_T).state_array(), P, LIMITS)
    h = 1e-5
    # mid-step times: the model's input (sigma_ddot) is held over 1 ms steps, so omega_dot
    # jumps by b du at the step edges
    for t in np.round(np.linspace(0.05, brake.rest_time, 7), 3) + 0.0005:
        a, b, c = brake.sample(t - h), brake.sample(t), brake.sample(t + h)
        v = (c.position - a.position) / (2 * h)
        np.testing.assert_allclose(v, centre_velocity(b.omega, P.shell_radius)[:2], atol=1e-6,
                                   err_msg='rolling without slip: p_dot = R (w_y, -w_x)')
        np.testing.assert_allclose((c.q - a.q) / (2 * h), b.q_dot, atol=1e-4)
        np.testing.assert_allclose((c.omega - a.omega) / (2 * h), b.omega_dot, atol=1e-3)


def test_brake_from_peak_speed_respects_the_limits_and_is_nearly_consistent(plan):
    x = plan.sample(PEAK_SPEED_T).state_array()
    brake = plan_brake(x, P, LIMITS)
    assert brake.initial_speed > 1.1
    # the deceleration limit holds up to the b sigma_ddot transient of the lean's onset
    assert brake.peak_deceleration < 1.05 * LIMITS.max_deceleration_mps2
    assert brake.peak_lean <= LIMITS.max_lean_rad
    taus, residuals = [], []
    for t in np.arange(0.0, brake.duration, 0.01):
        s = brake.sample(t)
        taus.append(np.max(np.abs(s.tau_ff)))
        residuals.append(np.max(np.abs(s.residual)))
    # the linear model at leans <= 0.46 rad: the shell rows miss by (1 - cos lean) terms only
    assert max(residuals) < 0.05 * max(taus), (
        f'shell residual {max(residuals):.3g} N m vs feedforward {max(taus):.3g} N m')


def test_brake_from_peak_speed_in_closed_loop(plan):
    x0, brake, h, x_end = _brake_run(plan, PEAK_SPEED_T, 200.0)
    v0 = P.shell_radius * math.hypot(x0[6], x0[7])
    a = LIMITS.max_deceleration_mps2
    p = LIMITS.response_rate
    t_rest = _rest_time(h)
    # bound: the saturated deceleration phase v0 / a plus the reference model's settling,
    # about 6 / p for its triple pole, plus half a second for the tracking
    assert t_rest <= v0 / a + 6.0 / p + 0.5, f'at rest after {t_rest:.2f} s (v0 {v0:.2f} m/s)'
    assert h[:, 2].max() < 0.6, 'the pendulum must not lean beyond the planned ~0.46 rad'
    assert h[:, 3].max() < 0.5 * ControllerParams().torque_limit
    dist = float(np.hypot(*(x_end[0:2] - x0[0:2])))
    ideal = v0 ** 2 / (2 * a)
    # no stop shorter than constant deceleration at the limit; at most the distance rolled at
    # v0 while the lean builds up (2 / p) more
    assert ideal - 0.01 <= dist <= ideal + v0 * 2.0 / p, (
        f'stopping distance {dist:.3f} m vs v0^2/(2a) = {ideal:.3f} m')


@pytest.mark.parametrize('rate_hz', [40.0, 20.0])
@pytest.mark.parametrize('t_start', [ACCELERATING_T, PEAK_SPEED_T, DECELERATING_T])
def test_safe_stop_holds_at_degraded_control_rates(plan, t_start, rate_hz):
    x0, brake, h, x_end = _brake_run(plan, t_start, rate_hz)
    t_rest = _rest_time(h)
    assert t_rest < brake.rest_time + 4.0, f'not at rest {t_rest:.2f} s into the brake'
    assert h[:, 2].max() < ControllerParams().lean_command_limit, 'the pendulum swung over'
    assert h[:, 3].max() <= ControllerParams().torque_limit
    assert np.hypot(*(x_end[0:2] - brake.stop_position)) < 0.05, (
        'the robot ends where the brake stops (within 5 cm)')


def test_fat_adaptation_at_40_hz_breaks_the_stop(plan):
    """Why stop_controller_params switches FAT off: with it the same stop does not hold."""
    _, brake, h, _ = _brake_run(plan, PEAK_SPEED_T, 40.0, adaptive_rule=False)
    assert _rest_time(h) == math.inf or h[:, 2].max() > 1.3, (
        'the FAT loop at 40 Hz was expected to limit-cycle or swing over')
