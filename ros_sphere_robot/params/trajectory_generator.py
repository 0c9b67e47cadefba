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
Parameters of the trajectory_generator node itself: :class:`GeneratorParams` (no prefix).

The node's other groups are core dataclasses: ``limits.`` (``core.planner.PlanLimits``),
``reference.`` (``core.reference.ReferenceOptions``), ``path.`` (``core.paths.PathLimits``)
and ``robot.`` (``core.model.SphereParams``).
"""

from __future__ import annotations

from dataclasses import dataclass

from ros_sphere_robot.core.parameters import check_fields, param
from ros_sphere_robot.core.paths import PLAN_MODES

__all__ = ['GeneratorParams']


@dataclass(frozen=True)
class GeneratorParams:
    """
    Parameters of the trajectory_generator node itself.

    Attributes
    ----------
    frame_id : str
        Floor frame of contact paths and of the published plans [-].
    sample_rate_hz : float
        Sampling rate of ``planned_trajectory`` / ``planned_shell_trajectory`` [Hz].
    path_rate_hz : float
        Sampling rate of ``planned_path`` and the path marker (display only) [Hz].
    diagnostics_rate_hz : float
        Rate of the periodic status [Hz].
    start_delay_s : float
        A plan made while idle starts this long after it is published, so that it reaches
        the controller before it starts (the robot holds still meanwhile) [s].
    replan_margin_s : float
        A plan running is cut at its first rest point at least this far ahead: time to plan
        and deliver the new path [s].
    state_timeout_s : float
        A plan that waits this long for the robot's state is reported (WARN) [s].
    max_points : int
        Largest number of samples in one published trajectory (bounds the message size) [-].
    rest_speed_mps : float
        The robot counts as at rest below this centre speed (reported in diagnostics) [m/s].
    planning_budget_s : float
        Compute time one plan may take (checked before every segment); a path that needs
        more is refused, the goal aborted. It blocks the node's executor for at most this
        long per rest point tried (3 at most) [s].
    mode : str
        How contact paths are rolled: ``'polyline'`` stops at every vertex (exact);
        ``'continuous'`` rolls a smoothed curve through every pose without stopping
        (``continuous.*``; docs/paths.md, "Continuous mode") [-].

    """

    frame_id: str = param('odom', unit='-', description='Floor frame of contact paths and of '
                                                        'the published plans.')
    sample_rate_hz: float = param(200.0, unit='Hz', low=1.0, high=2000.0,
                                  description='Sampling rate of planned_trajectory and '
                                              'planned_shell_trajectory.')
    path_rate_hz: float = param(20.0, unit='Hz', low=0.1, high=2000.0,
                                description='Sampling rate of planned_path and the marker.')
    diagnostics_rate_hz: float = param(2.0, unit='Hz', low=0.1, high=100.0, read_only=True,
                                       description='Rate of the periodic diagnostics status.')
    start_delay_s: float = param(0.5, unit='s', low=0.0, high=10.0,
                                 description='Delay from publishing a plan made while idle '
                                             'to its start.')
    replan_margin_s: float = param(0.3, unit='s', low=0.0, high=10.0,
                                   description='A running plan is cut at its first rest point '
                                               'at least this far ahead.')
    state_timeout_s: float = param(0.5, unit='s', low=0.01, high=3600.0,
                                   description='A plan waiting this long for odom and '
                                               'joint_states is reported (WARN).')
    max_points: int = param(200000, unit='-', low=10, high=10000000,
                            description='Largest number of samples in one published '
                                        'trajectory.')
    rest_speed_mps: float = param(0.01, unit='m/s', low=0.0, high=10.0,
                                  description='Centre speed below which the robot is at rest.')
    planning_budget_s: float = param(1.0, unit='s', low=0.001, high=600.0,
                                     description='Compute time one plan may take (blocks the '
                                                 'node); a path needing more is refused.')
    mode: str = param('polyline', unit='-', choices=PLAN_MODES,
                      description="How contact paths are rolled: 'polyline' (a stop at every "
                                  "vertex, exact) or 'continuous' (a smoothed curve, no "
                                  'stops).')

    def __post_init__(self) -> None:
        check_fields(self)
