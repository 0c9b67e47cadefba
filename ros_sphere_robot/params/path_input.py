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
Parameters of the path_input node itself and of its closed-loop pose goals.

:class:`PathInputParams` has no prefix; :class:`PoseCorrectionParams` is under ``pose_goal.``
(the attitude check at the end of a pose goal's plan). The node's other groups are core
dataclasses: ``limits.`` (``core.paths.PathLimits``), ``pose_goal.``
(``core.orientation.PoseGoalOptions``), ``plan.`` (``core.planner.PlanLimits``) and
``robot.`` (``core.model.SphereParams``).
"""

from __future__ import annotations

from dataclasses import dataclass
import math

from ros_sphere_robot.core.parameters import check_fields, param
from ros_sphere_robot.core.paths import PLAN_MODES

__all__ = ['PathInputParams', 'PoseCorrectionParams']


@dataclass(frozen=True)
class PathInputParams:
    """
    Parameters of the path_input node itself.

    Attributes
    ----------
    frame_id : str
        Floor frame every goal must be expressed in (no transforms are applied) [-].
    odom_timeout_s : float
        A goal waiting this long for odometry is reported (WARN); it keeps waiting [s].
    diagnostics_rate_hz : float
        Rate of the periodic status [Hz].
    pose_solve_budget_s : float
        Compute time one goal pose may take (solver and candidate plans); then it is
        rejected. ``pose_goal.max_evaluations`` usually ends the work first, the same on
        every machine; this bounds it on a starved one [s].
    mode : str
        The trajectory generator's ``mode`` (keep them equal): ``'polyline'`` simplifies a
        goal path within ``limits.simplify_tolerance_m`` (every kept pose is a stop);
        ``'continuous'`` keeps every distinct pose (the generator smooths them) and refuses
        a goal pose with an orientation (its polyline is solved for the attitude it leaves,
        which a continuous roll does not keep) [-].

    """

    frame_id: str = param('odom', unit='-', description='Floor frame goals must be given in '
                                                        '(no transforms are applied).')
    odom_timeout_s: float = param(1.0, unit='s', low=0.01, high=3600.0,
                                  description='A goal waiting this long for odom is reported '
                                              '(WARN); it keeps waiting.')
    diagnostics_rate_hz: float = param(1.0, unit='Hz', low=0.1, high=100.0, read_only=True,
                                       description='Rate of the periodic diagnostics status.')
    pose_solve_budget_s: float = param(2.0, unit='s', low=0.01, high=600.0,
                                       description='Compute time one goal pose may take '
                                                   '(blocks the node); then it is rejected.')
    mode: str = param('polyline', unit='-', choices=PLAN_MODES,
                      description="The generator's mode (keep equal): 'continuous' keeps "
                                  'every pose of a goal path and refuses oriented goal poses.')

    def __post_init__(self) -> None:
        check_fields(self)


@dataclass(frozen=True)
class PoseCorrectionParams:
    """
    Closed-loop pose goals: the attitude check at the end of a plan (``pose_goal.``).

    Attributes
    ----------
    orientation_tolerance_rad : float
        A pose goal ends SUCCEEDED when the measured shell attitude is within this angle of
        the goal's at the end of a plan; above it a corrective polyline is planned [rad].
    max_corrections : int
        Corrective polylines one goal may get; then (or when the error grows past twice the
        first check's: diverging) the goal is ABORTED with a WARN (0: check only, never
        correct) [-].
    settle_speed_mps : float
        The check waits until the shell centre is slower than this: at the generator's
        "at rest" (0.01 m/s) the shell still turns 0.1 rad/s, and the controller is still
        settling the last millimetres [m/s].
    settle_timeout_s : float
        Longest wait for that (simulated or wall time of the node); then it checks anyway [s].

    """

    orientation_tolerance_rad: float = param(
        0.035, unit='rad', low=1e-6, high=math.pi,
        description='Attitude error a pose goal may end with (measured at the end of a '
                    'plan); above it a corrective polyline is planned.')
    max_corrections: int = param(
        3, unit='-', low=0, high=20,
        description='Corrective polylines per pose goal; then, or when the error grows past '
                    "twice the first check's, the goal is aborted with a WARN.")
    settle_speed_mps: float = param(
        0.002, unit='m/s', low=0.0, high=1.0,
        description='The end of a pose plan is checked once the shell centre is slower '
                    'than this.')
    settle_timeout_s: float = param(
        3.0, unit='s', low=0.0, high=60.0,
        description='Longest wait for the robot to settle before the check.')

    def __post_init__(self) -> None:
        check_fields(self)
