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

"""Tests of the gimbal motor model (core/actuator.py) and of the plant that applies it."""

import numpy as np
import pytest
from ros_sphere_robot.core.actuator import ActuatorParams, applied_torque, axis_torque
from ros_sphere_robot.core.dynamics import energy
from ros_sphere_robot.core.errors import InvalidInputError, ParameterError, SimulationError
from ros_sphere_robot.core.harness import run_closed_loop
from ros_sphere_robot.core.model import SphereParams, SphereState
from ros_sphere_robot.core.reference import plan_polyline
from ros_sphere_robot.core.simulation import SpherePlant

P = SphereParams()
# A motor whose no-load speed is below its rate limit, so every region of the map is reachable.
SLOW = ActuatorParams(stall_torque=1.5, no_load_speed=20.0, rate_limit=40.0)


def test_torque_speed_line_in_the_direction_of_motion():
    w = np.linspace(-SLOW.rate_limit, SLOW.rate_limit, 801)
    line = SLOW.stall_torque * np.clip(1.0 - np.abs(w) / SLOW.no_load_speed, 0.0, None)
    huge = 1e3 * np.sign(w)
    np.testing.assert_allclose(applied_torque(SLOW, huge, w), np.sign(w) * line, rtol=0,
                               atol=1e-15, err_msg='a driving command is capped by the '
                               'back-EMF line stall (1 - |w| / no_load), zero beyond no-load')
    inside = 0.999 * np.sign(w) * line
    assert np.array_equal(applied_torque(SLOW, inside, w), inside), (
        'a command the motor can give is applied as it is (the same floats)')
    assert axis_torque(0.3, 10.0, 2.0, 50.0, 30.0) == 0.3
    assert axis_torque(1.9, 10.0, 2.0, 50.0, 30.0) == pytest.approx(1.6), '2 (1 - 10 / 50)'


def test_braking_is_always_allowed_up_to_the_stall_torque():
    w = np.linspace(-SLOW.rate_limit, SLOW.rate_limit, 801)
    for brake in (0.2, 1.0, 1.5, 7.0):
        cmd = -brake * np.sign(w)
        expect = -np.minimum(brake, SLOW.stall_torque) * np.sign(w)
        np.testing.assert_array_equal(applied_torque(SLOW, cmd, w), expect, err_msg=(
            'against the motion the full stall torque is available at every speed'))
    at_rest = applied_torque(SLOW, [-9.0, 9.0], [0.0, 0.0])
    np.testing.assert_array_equal(at_rest, [-1.5, 1.5], err_msg='at rest: +-stall both ways')


def test_beyond_the_rate_limit_the_governor_brakes_whatever_is_commanded():
    for cmd in (-5.0, -0.1, 0.0, 0.1, 5.0):
        assert axis_torque(cmd, 40.5, 1.5, 20.0, 40.0) == -1.5
        assert axis_torque(cmd, -40.5, 1.5, 20.0, 40.0) == 1.5


def test_a_motor_cannot_add_more_power_than_stall_times_no_load_over_four():
    rng = np.random.default_rng(4)
    act = ActuatorParams()
    w = rng.uniform(-1.2 * act.rate_limit, 1.2 * act.rate_limit, 200000)
    tau = rng.uniform(-3.0, 3.0, w.size) * act.stall_torque
    power = applied_torque(act, tau, w) * w
    assert power.max() <= act.peak_power * (1.0 + 1e-12), (
        f'power {power.max():.4f} W beyond stall * no_load / 4 = {act.peak_power:.4f} W')
    line = np.linspace(0.0, SLOW.no_load_speed, 2001)
    best = np.max(applied_torque(SLOW, np.full(line.size, 1e3), line) * line)
    assert best == pytest.approx(SLOW.peak_power, rel=1e-6), 'reached at half the no-load speed'


def test_parameters_are_checked_and_shapes_broadcast():
    with pytest.raises(ParameterError, match='stall_torque'):
        ActuatorParams(stall_torque=0.0)
    with pytest.raises(ParameterError, match='rate_limit'):
        ActuatorParams(rate_limit=-1.0)
    with pytest.raises(ParameterError, match='enabled'):
        ActuatorParams(enabled=1)
    with pytest.raises(InvalidInputError):
        applied_torque(SLOW, [np.nan, 0.0], [0.0, 0.0])
    with pytest.raises(InvalidInputError):
        applied_torque(SLOW, np.zeros(2), np.zeros(3))
    assert applied_torque(SLOW, np.full((4, 3, 2), 9.0), [0.0, 10.0]).shape == (4, 3, 2)
    np.testing.assert_array_equal(applied_torque(ActuatorParams(enabled=False), [9.0, -9.0],
                                                 [30.0, 30.0]), [9.0, -9.0])
    np.testing.assert_array_equal(applied_torque(None, [9.0, -9.0], [30.0, 30.0]), [9.0, -9.0])
    with pytest.raises(ParameterError, match='actuator'):
        SpherePlant(P, actuator={'stall_torque': 1.0})


def spin_up(actuator, seconds, tau=(100.0, 0.0), q_dot=(0.0, 0.0)):
    """Run a plant in 1 ms steps from rest; return the states (N+1, 13) and torques (N, 2)."""
    plant = SpherePlant(P, actuator=actuator)
    x0 = SphereState.at_rest().to_array()
    x0[11:13] = q_dot
    plant.reset(x0)
    n = int(round(seconds / 1e-3))
    xs = np.empty((n + 1, 13))
    taus = np.empty((n, 2))
    xs[0] = plant.state
    for k in range(n):
        xs[k + 1] = plant.step(k * 1e-3, 1e-3, tau)
        taus[k] = plant.applied_torque
    return xs, taus


def test_rate_limit_holds_under_a_huge_constant_torque():
    act = ActuatorParams()
    with pytest.raises(SimulationError, match='q_dot'):
        spin_up(None, 3.0)                      # the ideal motor spins the pendulum up to 1000
    xs, taus = spin_up(act, 3.0)
    q_dot = np.abs(xs[:, 11:13])
    step = np.max(np.abs(np.diff(xs[:, 11:13], axis=0)))  # the most q_dot changes in 1 ms
    assert q_dot.max() > act.rate_limit - step, 'the spin-up must reach the governor'
    assert q_dot.max() <= act.rate_limit + step, (
        f'|q_dot| {q_dot.max():.3f} rad/s: the governor must catch the rate within one step '
        f'(rate limit {act.rate_limit} rad/s, at most {step:.3f} rad/s per step)')
    assert q_dot.max() < 1.03 * act.rate_limit
    assert np.abs(taus).max() == act.stall_torque, 'never more than the stall torque'


def test_the_governor_brakes_a_joint_that_starts_too_fast():
    act = ActuatorParams()
    xs, taus = spin_up(act, 0.2, tau=(0.0, 0.0), q_dot=(45.0, 0.0))
    assert taus[0, 0] == -act.stall_torque, 'above the limit: full braking, even for 0 N m'
    late = np.abs(xs[100:, 11])
    step = np.max(np.abs(np.diff(xs[:, 11])))
    assert late.max() <= act.rate_limit + step, 'braked down to the limit within 0.1 s'


def test_energy_gain_is_bounded_by_the_motor_power():
    act = ActuatorParams()
    xs, taus = spin_up(act, 2.0)
    e = np.array([energy(P, x) for x in xs])
    dt = 1e-3
    # dE/dt = tau . q_dot with tau held over each step: the gain of a step is tau . dq exactly.
    work = np.sum(taus * np.diff(xs[:, 9:11], axis=0), axis=1)
    np.testing.assert_allclose(np.diff(e), work, rtol=0, atol=1e-7,
                               err_msg='energy theorem with the applied (limited) torque')
    # The limit uses q_dot at the start of the step; within it q_dot moves by at most
    # max |dq_dot|, so the held torque's power can exceed the line's bound by stall * that.
    slack = act.stall_torque * np.max(np.abs(np.diff(xs[:, 11:13], axis=0)))
    assert np.max(work / dt) <= act.peak_power + slack, (
        f'{np.max(work / dt):.2f} W from one motor: beyond stall * no_load / 4 = '
        f'{act.peak_power:.2f} W (+ {slack:.2f} W of sampling slack)')


def test_disabled_or_never_limiting_actuator_is_the_ideal_plant_bit_for_bit():
    rng = np.random.default_rng(7)
    plants = [SpherePlant(P), SpherePlant(P, actuator=ActuatorParams(enabled=False)),
              SpherePlant(P, actuator=ActuatorParams()),
              SpherePlant(P, actuator=SLOW)]
    for p in plants:
        p.reset()
    for k in range(600):
        tau = rng.uniform(-0.05, 0.05, 2)           # well inside the limits
        states = [p.step(k * 5e-3, 5e-3, tau) for p in plants]
        assert plants[2].limited_substeps == 0
        for s in states[1:3]:
            assert np.array_equal(s, states[0]), 'an actuator that does not limit changes nothing'
        np.testing.assert_array_equal(plants[2].applied_torque, tau)
    big = np.array([5.0, -5.0])                          # limited by every enabled actuator
    ideal = plants[0].step(3.0, 5e-3, big)
    assert np.array_equal(plants[1].step(3.0, 5e-3, big), ideal), 'enabled=False is ideal'
    assert not np.array_equal(plants[2].step(3.0, 5e-3, big), ideal)
    assert plants[2].limited_substeps == 5, 'limited in each of the five 1 ms substeps'


def test_default_actuator_leaves_the_nominal_main_path_untouched():
    # The main-job path (docs/dynamics.md, "Actuator"): the default motors never limit it.
    path = np.array([[0.0, 0.0], [1.0, 0.0], [1.8, 0.6], [2.6, 0.6]])
    traj = plan_polyline(SphereState.at_rest(), path, P)
    res = run_closed_loop(traj, P, actuator=ActuatorParams())
    m = res.metrics(P.shell_radius)
    assert int(res.limited.sum()) == 0, 'the default motors must not limit a nominal plan'
    assert m.final_position_error < 1e-3
    assert m.max_q_dot < 0.8 * ActuatorParams().rate_limit, 'margin to the governor'
