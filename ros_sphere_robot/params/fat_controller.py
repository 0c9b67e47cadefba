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
Parameters of the fat_controller node itself: :class:`FatControllerParams` (no prefix).

The control law is ``controller.*`` (``core.controller.ControllerParams``), the supervisor
``supervisor.*`` (``core.supervisor.SupervisorParams``), the safe stop's brake ``brake.*``
(``core.braking.BrakeLimits``).
"""

from __future__ import annotations

from dataclasses import dataclass

from ros_sphere_robot.core.parameters import check_fields, param
from ros_sphere_robot.params.realtime import realtime_priority_param

__all__ = ['FatControllerParams']


@dataclass(frozen=True)
class FatControllerParams:
    """Rates and watchdog of the controller node (the control law is ``controller.*``)."""

    rate_hz: float = param(200.0, unit='Hz', low=1.0, high=2000.0, read_only=True,
                           description='Control rate of the timer mode (trigger_on_state '
                                       'false); with trigger_on_state the plant rate.')
    state_timeout_s: float = param(0.05, unit='s', low=1e-3, high=60.0,
                                   description='odom or joint_states older than this -> zero '
                                               'torque and an ERROR diagnostic.')
    trigger_on_state: bool = param(True, unit='-', read_only=True,
                                   description='Compute on every joint_states message (with '
                                               'its odom), dt from the stamps (default: '
                                               'lowest latency, the plant rate); false: on a '
                                               'timer at rate_hz.')
    diagnostics_rate_hz: float = param(1.0, unit='Hz', low=0.1, high=50.0, read_only=True,
                                       description='Rate of the diagnostics topic.')
    odom_wait_s: float = param(0.002, unit='s', low=0.0, high=0.02,
                               description='With trigger_on_state, how long a joint_states '
                                           'that came before its odom waits for it (then '
                                           'the next state answers; 3 in a row: odom gets '
                                           'its own callback).')
    max_plan_offset_m: float = param(0.1, unit='m', low=1e-3, high=100.0,
                                     description='A planned trajectory whose reference, when '
                                                 'first used, is farther than this from the '
                                                 'robot is refused (hold where it is).')
    realtime_priority: int = realtime_priority_param()

    def __post_init__(self) -> None:
        check_fields(self)
