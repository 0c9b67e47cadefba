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
Parameters of the plant_sim node itself and the simulation's initial state.

:class:`PlantSimParams` has no prefix (rates, frames, timeouts, modes); :class:`InitialState`
is under ``initial.`` (the state at start and after ``reset``). The node's other groups are
core dataclasses: ``robot.`` (``core.model.SphereParams``), ``perturbation.``
(``core.perturbations.Perturbations``), ``actuator.`` (``core.actuator.ActuatorParams``) and
``drive_stop.`` (``core.drive_stop.DriveStopParams``).
"""

from __future__ import annotations

from dataclasses import dataclass
import math

import numpy as np

from ros_sphere_robot.core.errors import InvalidInputError, ParameterError
from ros_sphere_robot.core.model import SphereState
from ros_sphere_robot.core.parameters import check_fields, param
from ros_sphere_robot.core.simulation import ADAPTIVE_METHODS
from ros_sphere_robot.params.realtime import realtime_priority_param

__all__ = ['PlantSimParams', 'InitialState']


@dataclass(frozen=True)
class PlantSimParams:
    """Rates, frames, timeouts and modes of the plant node (``robot.*`` etc. are separate)."""

    publish_rate_hz: float = param(200.0, unit='Hz', low=1.0, high=2000.0, read_only=True,
                                   description='Rate of the tick that integrates and publishes '
                                               'odom and joint_states.')
    integration_step_s: float = param(1e-3, unit='s', low=1e-5, high=0.01, read_only=True,
                                      description='Fixed RK4 step of the simulation '
                                                  '(1 ms = 1 kHz of simulated time).')
    markers_rate_hz: float = param(10.0, unit='Hz', low=0.0, high=200.0, read_only=True,
                                   description='Rate of the markers topic (0 disables it).')
    diagnostics_rate_hz: float = param(1.0, unit='Hz', low=0.1, high=50.0, read_only=True,
                                       description='Rate of the diagnostics topic.')
    command_timeout_s: float = param(0.1, unit='s', low=1e-3, high=60.0,
                                     description='An effort_cmd older than this (simulated '
                                                 'time with publish_clock) means the '
                                                 'controller is lost: drive safe stop.')
    max_catch_up_s: float = param(0.25, unit='s', low=1e-3, high=60.0,
                                  description='Most simulated time integrated in one tick; '
                                              'a longer stall of the process is skipped and '
                                              'reported, not integrated.')
    frame_id: str = param('odom', unit='-', read_only=True,
                          description='Floor frame of odom and markers.')
    child_frame_id: str = param('base_link', unit='-', read_only=True,
                                description='Shell frame (child_frame_id of odom).')
    publish_clock: bool = param(False, unit='-', read_only=True,
                                description='Drive simulated time: publish /clock from a wall '
                                            'timer (run the other nodes with use_sim_time).')
    real_time_factor: float = param(1.0, unit='', low=0.01, high=100.0, read_only=True,
                                    description='Simulated seconds per wall second when '
                                                'publish_clock is true (an upper bound with '
                                                'lockstep).')
    lockstep: bool = param(False, unit='-', read_only=True,
                           description='With publish_clock: advance the simulated time only '
                                       'once an effort_cmd has arrived after the last '
                                       'published state, so the closed loop does not depend '
                                       'on the machine load.')
    lockstep_timeout_s: float = param(1.0, unit='s', low=1e-3, high=60.0,
                                      description='Wall time lockstep waits for an effort_cmd '
                                                  'before advancing anyway (counted).')
    seed: int = param(0, unit='-', low=0, high=2 ** 31 - 1, read_only=True,
                      description='Seed of the measurement-noise generator.')
    method: str = param('rk4', unit='-', read_only=True, choices=('rk4',) + ADAPTIVE_METHODS,
                        description="Integrator: 'rk4' (compiled fixed step) or a scipy "
                                    'adaptive method (slow; offline checks only).')
    realtime_priority: int = realtime_priority_param()

    def __post_init__(self) -> None:
        check_fields(self)
        ratio = 1.0 / (self.publish_rate_hz * self.integration_step_s)
        if abs(ratio - round(ratio)) > 1e-9:
            raise ParameterError(f'PlantSimParams: the publication period 1/{self.publish_rate_hz}'
                                 f' Hz must be a whole number of integration steps of '
                                 f'{self.integration_step_s} s')


@dataclass(frozen=True)
class InitialState:
    """Initial state of the simulation (and of ``reset``); layout as ``SphereState``."""

    position: tuple[float, float] = param((0.0, 0.0), unit='m', low=-1e6, high=1e6,
                                          description='Shell centre (x, y) in the floor frame.')
    quaternion: tuple[float, float, float, float] = param(
        (0.0, 0.0, 0.0, 1.0), unit='', low=-1.0, high=1.0,
        description='Shell orientation (x, y, z, w), shell -> floor; normalised.')
    omega: tuple[float, float, float] = param((0.0, 0.0, 0.0), unit='rad/s', low=-100.0,
                                              high=100.0,
                                              description='Shell angular velocity, floor axes.')
    pendulum_hanging: bool = param(True, unit='-',
                                   description='Start with the pendulum hanging straight down '
                                               '(q computed from the orientation; q ignored).')
    q: tuple[float, float] = param((0.0, 0.0), unit='rad', low=-math.pi, high=math.pi,
                                   description='Gimbal angles (q1, q2) when not hanging.')
    q_dot: tuple[float, float] = param((0.0, 0.0), unit='rad/s', low=-100.0, high=100.0,
                                       description='Gimbal rates (q1_dot, q2_dot).')

    def __post_init__(self) -> None:
        check_fields(self)
        try:
            self.to_state()
        except InvalidInputError as exc:
            raise ParameterError(f'InitialState: {exc}') from exc

    def to_state(self) -> SphereState:
        """Return the initial :class:`SphereState`."""
        if self.pendulum_hanging:
            rest = SphereState.at_rest(self.position[0], self.position[1], self.quaternion)
            return SphereState(position=rest.position, quaternion=rest.quaternion,
                               omega=np.asarray(self.omega), q=rest.q,
                               q_dot=np.asarray(self.q_dot))
        return SphereState(position=np.asarray(self.position),
                           quaternion=np.asarray(self.quaternion), omega=np.asarray(self.omega),
                           q=np.asarray(self.q), q_dot=np.asarray(self.q_dot))
