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
Drive-side safe stop (core.drive_stop): a coasting or swinging robot is braked to rest.

The plant integrates with 1 ms RK4 substeps, the stop's torque is held over 5 ms periods (the
plant node's tick), as in plant_sim.
"""

import math

import numpy as np
import pytest

from ros_sphere_robot.core.braking import BrakeLimits
from ros_sphere_robot.core.controller import ControllerParams, FatTrackingController
from ros_sphere_robot.core.drive_stop import DriveSafeStop, DriveStopParams, DriveStopPhase
from ros_sphere_robot.core.errors import InvalidInputError
from ros_sphere_robot.core.kinematics import gimbal_axes, pendulum_axis
from ros_sphere_robot.core.model import SphereParams, SphereState
from ros_sphere_robot.core.planner import PlanLimits
from ros_sphere_robot.core.reference import plan_polyline
from ros_sphere_robot.core.simulation import SpherePlant

P = SphereParams()
DT = 0.005
PEAK_SPEED_T = 0.9375   # s: the 1 m swing's peak speed (as test_braking.py)


def _rolling(v0, heading=0.0):
    """
    Return a robot rolling at v0 [m/s] along ``heading``, the pendulum hanging still.

    The centre moves by R (omega_y, -omega_x); the pendulum does not turn with the shell: its
    absolute rate omega + E(q) q_dot is zero (E: the gimbal axes, which span the plane normal
    to the hanging pendulum, where the horizontal omega lies).
    """
    rest = SphereState.at_rest()
    w = v0 / P.shell_radius
    omega = np.array([-w * math.sin(heading), w * math.cos(heading), 0.0])
    q_dot = np.linalg.lstsq(gimbal_axes(rest.quaternion, float(rest.q[0])), -omega,
                            rcond=None)[0]
    return SphereState(position=rest.position, quaternion=rest.quaternion, omega=omega,
                       q=rest.q, q_dot=q_dot).to_array()


def _run(x0, stop, seconds, zero_torque=False):
    plant = SpherePlant(P, dt=1e-3)
    plant.reset(x0)
    t = 0.0
    if not zero_torque:
        stop.start(t, plant.state)
    speeds, phases = [], []
    while t < seconds - 1e-9:
        tau = np.zeros(2) if zero_torque else stop.update(t, DT, plant.measure())
        plant.step(t, DT, tau)
        t += DT
        speeds.append(P.shell_radius * math.hypot(*plant.state[6:8]))
        phases.append(None if zero_torque else stop.phase)
    return plant.state, np.array(speeds), phases


def test_zero_torque_coasts_which_is_why_the_drive_stops():
    x_end, speeds, _ = _run(_rolling(1.0), None, 3.0, zero_torque=True)
    assert speeds[-1] > 0.99 and x_end[0] > 2.9, (
        'with the gimbal free the pendulum hangs and the shell keeps rolling: 1 m/s coast')


@pytest.mark.parametrize('v0,heading', [(1.0, 0.0), (1.25, 2.0), (0.3, -1.0)])
def test_a_rolling_robot_is_braked_to_rest_within_the_brake_bounds(v0, heading):
    limits = BrakeLimits()
    stop = DriveSafeStop(P, DriveStopParams(brake=limits))
    x_end, speeds, phases = _run(_rolling(v0, heading), stop, 6.0)
    a, p = limits.max_deceleration_mps2, limits.response_rate
    moving = np.nonzero(speeds >= 0.01)[0]
    t_rest = (moving[-1] + 1) * DT if moving.size else 0.0
    assert t_rest <= v0 / a + 6.0 / p + 0.5, f'at rest after {t_rest:.2f} s (v0 {v0} m/s)'
    dist = float(np.hypot(*x_end[0:2]))
    ideal = v0 ** 2 / (2 * a)
    # no shorter than at the deceleration limit; no longer than that plus the distance rolled
    # at v0 while the reference model's triple pole at -p builds the lean (3 / p: the whole
    # stop of a small v0, whose brake never reaches the limit)
    assert ideal - 0.01 <= dist <= ideal + 3.0 * v0 / p, (
        f'stopped in {dist:.3f} m (v0^2/(2a) = {ideal:.3f} m, 3 v0/p = {3 * v0 / p:.3f} m)')
    assert np.hypot(*(x_end[0:2] - stop.brake.stop_position)) < 0.05, 'rests at the plan'
    assert stop.phase is DriveStopPhase.HOLDING and stop.at_rest
    e = pendulum_axis(x_end[2:6], x_end[9:11])
    assert e[2] < -math.cos(0.02), 'the pendulum hangs at the end'
    first_hold = phases.index(DriveStopPhase.HOLDING)
    assert first_hold * DT >= stop.brake.rest_time, 'not at rest before the plan is'


def test_a_stop_mid_swing_and_the_torque_off_variant():
    """From the swing's peak speed under the tracking controller; at rest the torque is off."""
    plan = plan_polyline(SphereState.at_rest(), [[1.0, 0.0]], P, PlanLimits())
    plant = SpherePlant(P, dt=1e-3)
    plant.reset(plan.sample(0.0).state_array())
    ctrl = FatTrackingController(ControllerParams())
    t = 0.0
    while t < PEAK_SPEED_T - 1e-9:
        tau, _ = ctrl.update(t, DT, plant.measure(), plan.sample(t))
        plant.step(t, DT, tau)
        t += DT
    stop = DriveSafeStop(P, DriveStopParams(hold_at_rest=False))
    stop.start(t, plant.state)
    peak = 0.0
    for _ in range(int(6.0 / DT)):
        tau = stop.update(t, DT, plant.measure())
        peak = max(peak, float(np.max(np.abs(tau))))
        plant.step(t, DT, tau)
        t += DT
    assert stop.phase is DriveStopPhase.TORQUE_OFF
    assert np.all(tau == 0.0), 'torque off at rest'
    assert peak <= ControllerParams().torque_limit
    x = plant.state
    assert P.shell_radius * math.hypot(*x[6:8]) < 0.01, 'at rest with the torque off'
    x_rest = x.copy()
    for _ in range(200):                       # a second more, torque off: it stays
        plant.step(t, DT, np.zeros(2))
        t += DT
    assert np.hypot(*(plant.state[0:2] - x_rest[0:2])) < 0.01


def test_misuse_raises_and_release_hands_back():
    stop = DriveSafeStop(P)
    with pytest.raises(InvalidInputError):
        stop.update(0.0, DT, SphereState.at_rest().to_array())
    stop.start(0.0, SphereState.at_rest().to_array())
    assert stop.active and stop.stops == 1
    stop.release()
    assert not stop.active and stop.brake is None
