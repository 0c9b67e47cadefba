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
Drive-side safe stop: what the motor drivers do when their command stream is lost.

Zero torque does not stop a rolling sphere: with the gimbal free the pendulum hangs and the
shell coasts (1 m/s for ever on a level floor without rolling resistance). A motor driver
that loses its command stream therefore runs a stop of its own, in the manner of the
*safe stop 1* of IEC 61800-5-2 (SS1: a monitored, controlled deceleration, then standstill),
from its own measurement of the state:

1. **braking**: a planned brake from the measured state to rest with the pendulum hanging
   (``core.braking.plan_brake``, limits :class:`~ros_sphere_robot.core.braking.BrakeLimits`),
   tracked by the backstepping law without adaptation
   (``FatTrackingController`` with ``adaptive=False``: the controller's safe stop, proven down
   to 15-20 Hz in ``test/core/test_braking.py``);
2. **at rest** (the brake's reference has come to rest, and the measured centre speed and
   pendulum rate have stayed below ``rest_speed_mps`` / ``rest_pendulum_rate_rad_s`` for
   ``rest_time_s``): hold the stop pose (``hold_at_rest``, default: like SS2's standstill it
   also holds on a slope) or switch the torque off (SS1 ending in STO; the hanging pendulum
   keeps a robot at rest on a level floor).

A stop once begun completes: a command stream that returns while braking does not take the
motors back before the robot is at rest (the caller decides; :attr:`DriveSafeStop.at_rest`).
Bounds (``test/core/test_drive_stop.py``): from a steady speed v0 the robot rests within
``v0 / a + 6 / p + 0.5`` s of the start of the stop and ``v0^2 / (2 a) + 3 v0 / p`` of where
it began (a = ``brake.max_deceleration_mps2``, p = ``brake.response_rate``; 3 v0 / p is
rolled while the triple pole of the brake's reference model builds the lean): 0.70 m in
2.0 s from 1 m/s with the defaults, where zero torque coasts on at 1 m/s.

Pure and ROS-free: time is an argument (``t`` [s] on the caller's time base, ``dt`` the
interval the torque is held); the state layout is ``core/model.py``'s.
"""

from __future__ import annotations

from dataclasses import dataclass, field, replace
import enum
import math

import numpy as np
from numpy.typing import ArrayLike, NDArray

from ros_sphere_robot.core.braking import BrakeLimits, BrakeReference, plan_brake
from ros_sphere_robot.core.controller import ControllerParams, FatTrackingController
from ros_sphere_robot.core.errors import InvalidInputError, ParameterError
from ros_sphere_robot.core.model import SphereParams
from ros_sphere_robot.core.monitoring import tracking_sample
from ros_sphere_robot.core.parameters import check_fields, param

__all__ = ['DriveStopParams', 'DriveStopPhase', 'DriveSafeStop']

FloatArray = NDArray[np.float64]


@dataclass(frozen=True)
class DriveStopParams:
    """
    Parameters of the drive-side safe stop (ROS parameters ``drive_stop.*`` of the plant).

    The rest thresholds are the controller supervisor's (``supervisor.rest_*``); the brake
    limits are the controller's ``brake.*`` defaults (``BrakeLimits``: 1 m/s^2, lean 0.7 rad).
    """

    enabled: bool = param(True, unit='-',
                          description='On loss of the command stream brake to rest and hold '
                                      '(false: zero torque, the robot coasts).')
    hold_at_rest: bool = param(True, unit='-',
                               description='At rest after the stop keep holding the stop '
                                           'pose (false: torque off).')
    rest_speed_mps: float = param(0.01, unit='m/s', low=1e-4, high=10.0,
                                  description='Shell centre speed below which the stopped '
                                              'robot is at rest.')
    rest_pendulum_rate_rad_s: float = param(0.05, unit='rad/s', low=1e-4, high=100.0,
                                            description='Pendulum rate below which the '
                                                        'stopped robot is at rest.')
    rest_time_s: float = param(0.25, unit='s', low=0.0, high=60.0,
                               description='Time below both rest thresholds (after the '
                                           'planned brake has ended) that completes the '
                                           'stop.')
    brake: BrakeLimits = field(default_factory=BrakeLimits)

    def __post_init__(self) -> None:
        check_fields(self)


class DriveStopPhase(enum.Enum):
    """Phase of the drive-side stop."""

    OFF = 'off'              # the controller's commands drive the motors
    BRAKING = 'braking'      # tracking the planned brake
    HOLDING = 'holding'      # at rest, holding the stop pose
    TORQUE_OFF = 'torque_off'  # at rest, motors off (hold_at_rest false)


class DriveSafeStop:
    """
    Brake to rest from the measured state, then hold: the drivers' stop on command loss.

    Parameters
    ----------
    robot : SphereParams
        The drivers' model of the robot (the plant's ``robot.*``).
    params : DriveStopParams
        Limits and rest thresholds.
    controller : ControllerParams, optional
        Gains and torque limit of the stop's tracking law (default ``ControllerParams()``);
        its ``model`` is replaced by ``robot`` and its adaptation switched off.

    Attributes
    ----------
    phase : DriveStopPhase
        Current phase.
    brake : BrakeReference or None
        The brake being tracked (None when off).
    stops : int
        Number of stops started.

    """

    def __init__(self, robot: SphereParams, params: DriveStopParams | None = None,
                 controller: ControllerParams | None = None) -> None:
        if not isinstance(robot, SphereParams):
            raise ParameterError(f'robot must be a SphereParams, got {type(robot).__name__}')
        self.params = DriveStopParams() if params is None else params
        if not isinstance(self.params, DriveStopParams):
            raise ParameterError('params must be a DriveStopParams')
        base = ControllerParams() if controller is None else controller
        self.robot = robot
        self._law = replace(base, model=robot, adaptive=False)
        self._controller = FatTrackingController(self._law)
        self.phase = DriveStopPhase.OFF
        self.brake: BrakeReference | None = None
        self.stops = 0
        self._t0 = 0.0
        self._rest_since: float | None = None
        self.last_speed_mps = 0.0

    @property
    def active(self) -> bool:
        """Whether the stop has the motors (braking, holding or torque off)."""
        return self.phase is not DriveStopPhase.OFF

    @property
    def at_rest(self) -> bool:
        """Whether the stop has completed: the robot is at rest (holding or torque off)."""
        return self.phase in (DriveStopPhase.HOLDING, DriveStopPhase.TORQUE_OFF)

    def start(self, t: float, state: ArrayLike) -> BrakeReference:
        """
        Begin a stop at time ``t`` [s] from the measured ``state`` (13,): plan the brake.

        Returns
        -------
        BrakeReference
            The planned brake (``stop_distance`` [m], ``duration`` [s]).

        Raises
        ------
        InvalidInputError
            Non-finite t, a malformed state or one at the gimbal singularity.

        """
        if not math.isfinite(t):
            raise InvalidInputError(f't must be finite, got {t!r}')
        self.brake = plan_brake(state, self.robot, self.params.brake)
        self.last_speed_mps = self.brake.initial_speed
        self._controller.reset()
        self._t0 = float(t)
        self._rest_since = None
        self.phase = DriveStopPhase.BRAKING
        self.stops += 1
        return self.brake

    def update(self, t: float, dt: float, state: ArrayLike) -> FloatArray:
        """
        Return the torques (2,) [N m] to hold over [t, t + dt] for the measured ``state``.

        Advances the phase: BRAKING becomes HOLDING (or TORQUE_OFF) once the brake's
        reference is at rest and the measured speed and pendulum rate have stayed below the
        rest thresholds for ``rest_time_s``.

        Raises
        ------
        InvalidInputError
            No stop started, non-finite times, a malformed state.

        """
        if self.brake is None or not self.active:
            raise InvalidInputError('no drive stop is active (call start first)')
        if not (math.isfinite(t) and math.isfinite(dt) and dt >= 0.0):
            raise InvalidInputError(f't and dt must be finite, dt >= 0, got {t!r}, {dt!r}')
        x = np.asarray(state, dtype=float)
        sample = tracking_sample(x, 0.0, False, self.robot.shell_radius)
        self.last_speed_mps = sample.speed_mps
        s = float(t) - self._t0
        if self.phase is DriveStopPhase.BRAKING:
            p = self.params
            quiet = (sample.speed_mps < p.rest_speed_mps
                     and sample.pendulum_rate_rad_s < p.rest_pendulum_rate_rad_s)
            if s < self.brake.rest_time or not quiet:
                self._rest_since = None
            elif self._rest_since is None:
                self._rest_since = s
            if self._rest_since is not None and s - self._rest_since >= p.rest_time_s:
                self.phase = (DriveStopPhase.HOLDING if p.hold_at_rest
                              else DriveStopPhase.TORQUE_OFF)
        if self.phase is DriveStopPhase.TORQUE_OFF:
            return np.zeros(2)
        s_ref = self._controller.reference_time(s, float(dt))
        reference = self.brake.sample(max(0.0, s_ref))
        tau, _ = self._controller.update(float(t), float(dt), x, reference)
        return tau

    def release(self) -> None:
        """End the stop: the controller's commands drive the motors again."""
        self.phase = DriveStopPhase.OFF
        self.brake = None
        self._rest_since = None
