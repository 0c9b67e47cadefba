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

"""Durations from limits: the shortest swings that respect them, splitting, quantum."""

import numpy as np
import pytest

from ros_sphere_robot.core.errors import InvalidInputError, ParameterError, UnreachableError
from ros_sphere_robot.core.model import SphereParams
from ros_sphere_robot.core.planner.durations import PlanLimits, swings_within_limits
from ros_sphere_robot.core.planner.geometric_phase import GeometricPhasePlanner
from ros_sphere_robot.core.reduced import CartPole, HoopPendulum, PlanarBallbot


HOOP = HoopPendulum.from_sphere(SphereParams())


def _check_respects(plans, limits, phi_des):
    assert sum(p.phi_des for p in plans) == pytest.approx(phi_des, rel=1e-12)
    for p in plans:
        peak_input, peak_speed = p.peaks()
        assert p.peak_swing <= limits.max_swing_rad + 1e-12, 'swing limit'
        if limits.max_torque_nm:
            assert peak_input <= limits.max_torque_nm * (1 + 1e-12), 'torque limit'
        if limits.max_speed_mps:
            assert peak_speed <= limits.max_speed_mps * (1 + 1e-12), 'speed limit'
        if limits.max_swing_rate_rad_s:
            assert p.peak_swing_rate() <= limits.max_swing_rate_rad_s * (1 + 1e-12), 'rate'
        if limits.max_duration_s:
            assert p.duration <= limits.max_duration_s + 1e-12, 'duration limit'
        assert abs(p.phi_end - p.phi_des) < 1e-9


@pytest.mark.parametrize('limits', [
    PlanLimits(),
    PlanLimits(max_swing_rad=0.6),
    PlanLimits(max_torque_nm=0.3),
    PlanLimits(max_speed_mps=0.5),
    PlanLimits(max_swing_rate_rad_s=3.0),
    PlanLimits(max_swing_rad=1.5, max_torque_nm=0.5, max_speed_mps=1.0,
               max_swing_rate_rad_s=4.0),
], ids=['default', 'swing', 'torque', 'speed', 'rate', 'all'])
def test_chosen_duration_is_the_shortest_that_respects_the_limits(limits):
    planner = GeometricPhasePlanner(HOOP)
    phi_des = 12.0  # 1.2 m of travel
    plans = planner.plan_with_limits(phi_des, limits)
    assert len(plans) == 1, 'no maximum duration: one swing'
    _check_respects(plans, limits, phi_des)
    # A swing shorter by two resolution steps violates a limit (or is out of reach).
    shorter = plans[0].duration - 2 * limits.duration_resolution_s
    try:
        plan = planner.plan(phi_des, shorter)
    except UnreachableError:
        return
    peak_input, peak_speed = plan.peaks()
    violated = (plan.peak_swing > limits.max_swing_rad
                or (limits.max_torque_nm and peak_input > limits.max_torque_nm)
                or (limits.max_speed_mps and peak_speed > limits.max_speed_mps)
                or (limits.max_swing_rate_rad_s
                    and plan.peak_swing_rate() > limits.max_swing_rate_rad_s))
    assert violated, f'T = {shorter:.4f} s would also respect the limits: not the shortest'


def test_a_short_move_is_slowed_to_the_swing_rate_limit():
    """Without a rate limit 1 cm is a 0.25 s swing at 16.5 rad/s; with 8 rad/s, slower."""
    planner = GeometricPhasePlanner(HOOP, shape='optimised')
    fast = planner.plan_with_limits(0.1, PlanLimits(max_swing_rad=0.6))[0]
    assert fast.peak_swing_rate() > 12.0, 'the case the limit is for'
    slow = planner.plan_with_limits(0.1, PlanLimits(max_swing_rad=0.6,
                                                    max_swing_rate_rad_s=8.0))[0]
    assert slow.peak_swing_rate() <= 8.0 * (1 + 1e-12) and slow.duration > fast.duration
    assert abs(slow.phi_end - 0.1) < 1e-9
    # a long move is not slowed: its swing is slower than the limit already
    long = PlanLimits(max_swing_rad=0.6)
    assert planner.plan_with_limits(10.0, long)[0].duration == planner.plan_with_limits(
        10.0, PlanLimits(max_swing_rad=0.6, max_swing_rate_rad_s=8.0))[0].duration


def test_splitting_into_several_swings_when_a_maximum_duration_is_set():
    planner = GeometricPhasePlanner(HOOP)
    limits = PlanLimits(max_duration_s=1.0, max_swing_rad=1.2)
    plans = planner.plan_with_limits(20.0, limits)
    n = len(plans)
    assert n > 1, 'one swing of <= 1 s cannot travel 2 m'
    _check_respects(plans, limits, 20.0)
    assert planner.plan_with_limits(20.0 / n, limits)[0].duration == pytest.approx(
        plans[0].duration)
    # n is the smallest count: n - 1 swings cannot fit in 1 s within the swing limit.
    fewer = PlanLimits(max_duration_s=1.0, max_swing_rad=1.2, max_swings=n - 1)
    with pytest.raises(UnreachableError, match='swing'):
        planner.plan_with_limits(20.0, fewer)


@pytest.mark.parametrize('limits, phi', [
    (PlanLimits(), 12.0), (PlanLimits(max_torque_nm=0.3), 12.0),
    (PlanLimits(max_duration_s=0.997), 22.5), (PlanLimits(fixed_duration_s=1.503), 2.0)],
    ids=['swing', 'torque', 'max-duration', 'fixed'])
def test_quantised_durations_stay_within_the_limits(limits, phi):
    """Durations on a 5 ms grid: still within every limit; a fixed duration is kept exactly."""
    q = 0.005
    planner = GeometricPhasePlanner(HOOP)
    plans = planner.plan_with_limits(phi, limits, quantum=q)
    _check_respects(plans, limits, phi)
    T = plans[0].duration
    if limits.fixed_duration_s:
        assert T == limits.fixed_duration_s
        return
    assert T / q == pytest.approx(round(T / q), abs=1e-9), 'a multiple of the quantum'
    free = planner.plan_with_limits(phi, limits)
    if limits.max_duration_s:
        # 8 swings fit in 0.997 s, not in the 0.995 s of the grid: one more swing
        assert len(plans) == len(free) + 1 and T <= 0.995 + 1e-12
    else:
        assert len(plans) == len(free)
        assert free[0].duration <= T < free[0].duration + q + 1e-9, 'the next multiple up'
    with pytest.raises(InvalidInputError, match='quantum'):
        planner.plan_with_limits(phi, limits, quantum=-1.0)


def test_fixed_duration_stays_possible():
    planner = GeometricPhasePlanner(HOOP)
    plans = planner.plan_with_limits(-2.0, PlanLimits(fixed_duration_s=1.5))
    assert len(plans) == 1 and plans[0].duration == 1.5
    assert plans[0].phi_end == pytest.approx(-2.0, abs=1e-9)
    split = planner.plan_with_limits(8.0, PlanLimits(fixed_duration_s=1.0, max_swing_rad=3.0))
    assert len(split) == 3 and all(p.duration == 1.0 for p in split), (
        'beyond the 3.29 rad reach of 1 s: three swings of 8/3 rad')
    rest = planner.plan_with_limits(0.0, PlanLimits())
    assert len(rest) == 1 and rest[0].theta_m == 0.0


@pytest.mark.parametrize('system', [CartPole(), PlanarBallbot()], ids=['cart-pole', 'ballbot'])
def test_limits_on_the_other_systems(system):
    planner = GeometricPhasePlanner(system)
    limits = PlanLimits(max_swing_rad=0.5, max_torque_nm=5.0 if system.input_unit == 'N'
                        else 20.0)
    plans = planner.plan_with_limits(1.0, limits)
    _check_respects(plans, limits, 1.0)


def test_plan_limits_validation():
    with pytest.raises(ParameterError, match='max_swing_rad'):
        PlanLimits(max_swing_rad=4.0)
    with pytest.raises(ParameterError, match='min_duration_s'):
        PlanLimits(max_duration_s=0.1)
    with pytest.raises(ParameterError, match='max_speed_mps'):
        PlanLimits(max_speed_mps=-1.0)


def test_durations_with_limits_are_those_of_the_b44_swing():
    """Same durations whatever the shape; the optimised swing is used where it fits."""
    shapes_seen = set()
    for system, phi, limits in [
            (HOOP, 12.0, PlanLimits()), (HOOP, 12.0, PlanLimits(max_torque_nm=0.3)),
            (HOOP, 20.0, PlanLimits(max_duration_s=1.0)),
            (PlanarBallbot(), 1.0, PlanLimits(max_swing_rad=0.5)),
            (CartPole(), 1.0, PlanLimits(max_swing_rad=0.5, max_torque_nm=5.0))]:
        beta = GeometricPhasePlanner(system).plan_with_limits(phi, limits)
        opt = GeometricPhasePlanner(system, shape='optimised').plan_with_limits(phi, limits)
        assert [p.duration for p in opt] == [p.duration for p in beta]
        _check_respects(opt, limits, phi)
        for p, b in zip(opt, beta):
            assert p.cost <= b.cost
            shapes_seen.add(p.shape)
    # the ballbot's optimised swing peaks above the B(4, 4) one: at its swing limit it is
    # replaced; the hoop's peaks lower and is kept
    assert shapes_seen == {'optimised', 'beta44'}


def test_plan_with_limits_checks_its_inputs_and_delegates_the_search():
    planner = GeometricPhasePlanner(HOOP)
    with pytest.raises(InvalidInputError, match='phi_des'):
        planner.plan_with_limits(float('nan'), PlanLimits())
    with pytest.raises(InvalidInputError, match='PlanLimits'):
        planner.plan_with_limits(1.0, {'max_swing_rad': 1.0})
    limits = PlanLimits(max_torque_nm=0.3)
    direct = swings_within_limits(planner, 5.0, limits, 0.005)
    via = planner.plan_with_limits(5.0, limits, quantum=0.005)
    assert [(p.duration, p.coefficients) for p in direct] == [
        (p.duration, p.coefficients) for p in via]
    rest = swings_within_limits(planner, 0.0, PlanLimits(min_duration_s=0.3))
    assert len(rest) == 1 and rest[0].duration == 0.3 and rest[0].theta_m == 0.0
    np.testing.assert_array_equal(rest[0].sample(np.linspace(0.0, 0.3, 7)).phi, 0.0)
