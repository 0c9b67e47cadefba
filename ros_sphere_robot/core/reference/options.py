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
Options of the polyline reference generator (the trajectory generator's ``reference.*``).

Used by the swing check (``grid_points``, ``min_gimbal_cos``: ``core/reference/swing.py``), the
polyline planner (dwell, tacking, time quantum, swing shape: ``core/reference/polyline.py``)
and, for its default gimbal margin, the smooth mode.

Conventions
-----------
SI units (angles of the tacking in degrees, as the ROS parameters give them); each field is a
:func:`~ros_sphere_robot.core.parameters.param` with its range, checked on construction
(:class:`~ros_sphere_robot.core.errors.ParameterError`).
"""

from __future__ import annotations

from dataclasses import dataclass

from ros_sphere_robot.core.parameters import check_fields, param
from ros_sphere_robot.core.planner import SWING_SHAPES

__all__ = ['ReferenceOptions']


@dataclass(frozen=True)
class ReferenceOptions:
    """
    Options of the reference generator (ROS parameters of the trajectory generator).

    Attributes
    ----------
    min_gimbal_cos : float
        Smallest ``|cos q2|`` a planned motion may reach; segments passing nearer the gimbal
        singularity are rejected [-].
    max_gimbal_rate_rad_s : float
        Largest gimbal rate ``|q_dot|`` a planned motion may ask for; a swing needing more is
        treated as one passing too near the singularity (rejected, or tacked), since the rates
        grow as ``1 / |cos q2|`` there; 0 (default): no check. The stack sets 24 rad/s, 80 % of
        the gimbal motors' rate governor (``ActuatorParams.rate_limit``, 30 rad/s), which a
        plan must not need [rad/s].
    dwell_s : float
        Extra rest at every interior vertex [s].
    grid_points : int
        Samples per swing used to check the gimbal and unwrap q1 at plan time [-].
    auto_tack : bool
        Replace a segment that would pass near the gimbal singularity by a zigzag of legs
        through the same end points (like a sailing boat tacking: off the bad direction the
        pendulum's path in the shell frame stays clear of the singularity) [-].
    tack_angles_deg : tuple of float
        Angles of the zigzag legs from the straight line, tried in order [deg].
    max_tack_legs : int
        Most legs of a zigzag (2, 4, ... are tried) [-].
    time_quantum_s : float
        Swing durations are rounded up to a multiple of this (re-planned; a slower swing
        stays within the limits), so that every swing starts and ends on the sample grid of
        a fixed-rate consumer (200 Hz messages, 1 kHz control) and no torque jump falls
        inside a sample or hold interval [s]; 0 keeps the planner's durations.
    swing_shape : str
        Swing of the hoop-pendulum plans when no planner is given: ``'optimised'`` (default,
        the minimum-effort odd swing, within 0.2 % of the optimal control's effort up to 70 %
        of the reach) or ``'beta44'`` (the thesis's B(4, 4) swing); see
        :mod:`ros_sphere_robot.core.planner` [-].

    """

    min_gimbal_cos: float = param(0.1, unit='', low=1e-4, high=0.9,
                                  description='Smallest |cos q2| allowed along a reference '
                                              '(distance from the gimbal singularity).')
    max_gimbal_rate_rad_s: float = param(0.0, unit='rad/s', low=0.0, high=1e4,
                                         description='Largest gimbal rate a reference may '
                                                     "ask for (keep it under the motors' "
                                                     'rate governor); 0: no check.')
    dwell_s: float = param(0.0, unit='s', low=0.0, high=60.0,
                           description='Extra rest at every interior vertex.')
    grid_points: int = param(129, unit='-', low=9, high=100000,
                             description='Samples per swing for the gimbal check and the q1 '
                                         'unwrapping at plan time.')
    auto_tack: bool = param(True, unit='-',
                            description='Replace a segment the gimbal cannot roll by a zigzag '
                                        'of legs through the same end points.')
    tack_angles_deg: tuple[float, ...] = param((25.0, 40.0, 55.0), unit='deg', low=1.0,
                                               high=80.0,
                                               description='Angles from the straight line '
                                                           'tried for the zigzag legs.')
    max_tack_legs: int = param(4, unit='-', low=2, high=64,
                               description='Most legs a zigzag may use (even).')
    time_quantum_s: float = param(0.005, unit='s', low=0.0, high=1.0,
                                  description='Swing durations are rounded up to a multiple '
                                              'of this (aligns swing ends with fixed-rate '
                                              'sampling); 0: off.')
    swing_shape: str = param('optimised', unit='-', choices=SWING_SHAPES,
                             description="Swing of the plans: 'optimised' (minimum-effort odd "
                                         "swing) or 'beta44' (the thesis's B(4,4) swing).")

    def __post_init__(self) -> None:
        check_fields(self)
