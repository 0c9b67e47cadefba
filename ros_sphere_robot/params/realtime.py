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
The ``realtime_priority`` parameter of the loop nodes (plant_sim, fat_controller).

The node layer applies it (``nodes.realtime.request_fifo``, on the wall clock only).
"""

from __future__ import annotations

from typing import Any

from ros_sphere_robot.core.parameters import param

__all__ = ['FIFO_PRIORITY_MAX', 'realtime_priority_param']

FIFO_PRIORITY_MAX = 99          # Linux's SCHED_FIFO range is 1..99


def realtime_priority_param() -> Any:
    """Return the ``realtime_priority`` parameter field of a loop node's dataclass."""
    return param(50, unit='-', low=0, high=FIFO_PRIORITY_MAX, read_only=True,
                 description='SCHED_FIFO priority of every thread of the node when it runs on '
                             'the wall clock (as ros2_control; needs an rtprio limit or '
                             'CAP_SYS_NICE, else one WARN and time-shared scheduling); 0: '
                             'time-shared.')
