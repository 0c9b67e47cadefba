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
Replanning a moving continuous plan: a splice, or else a stop on the way and a fresh plan.

:func:`replan_continuous` is the trajectory generator's policy for a new contact path while a
continuous plan runs. It tries :func:`~.splice.splice_continuous` (no stop); a new path that
cannot be joined from the motion the robot is committed to (a merge tighter than the turn
limit, a lean or torque over its limit, a goal too close to stop at) is rolled instead after a
stop: the robot brakes along its current curve (a splice onto the point of that curve at the
braking distance, so the braking is itself continuous with the motion) and the new path is
planned from rest where it stops. Where the old plan would stop sooner than that point (it is
braking into its own end), the new path is planned from the old plan's end.

Conventions
-----------
As :mod:`.continuous`. Times are on the old plan's clock shifted by ``t_splice``: the pieces
returned start at their offset from the splice [s].
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
from numpy.typing import ArrayLike
from ros_sphere_robot.core.errors import PathError, UnreachableError
from ros_sphere_robot.core.model import SphereParams
from ros_sphere_robot.core.planner import PlanLimits
from ros_sphere_robot.core.reference.continuous import ContinuousOptions, ContinuousTrajectory
from ros_sphere_robot.core.reference.options import ReferenceOptions
from ros_sphere_robot.core.reference.splice import splice_continuous

__all__ = ['Replan', 'replan_continuous']

_STOP_MARGIN = 1.5      # braking distance asked / v^2 / (2 a): room for the smoothing
_STOP_EXTRA_M = 0.17    # the splice's lead-in and blend beyond the kept motion, plus 0.05 m


@dataclass(frozen=True)
class Replan:
    """
    How a moving continuous plan was replanned.

    Attributes
    ----------
    pieces : tuple of (float, ContinuousTrajectory)
        ``(offset_s, plan)``: each plan starts ``offset_s`` after the splice [s]; the last one
        ends at the new goal.
    how : str
        ``'spliced'`` (no stop), ``'braked'`` (a stop on the current curve, then the new path
        from rest) or ``'after_end'`` (the new path from the old plan's end).
    why : str
        Why it was not spliced ('' when it was).

    """

    pieces: tuple[tuple[float, ContinuousTrajectory], ...]
    how: str
    why: str = ''


def _arc_and_speed(old: ContinuousTrajectory, t: float) -> tuple[float, float]:
    """Arc length [m] and speed [m/s] of ``old``'s time law at its time ``t``."""
    law = old.law
    times = old.motion_start_s + law.dt * np.arange(len(law.s))
    return float(np.interp(t, times, law.s)), float(np.interp(t, times, law.s_dot))


def replan_continuous(old: ContinuousTrajectory, t_splice: float, vertices: ArrayLike,
                      params: SphereParams = SphereParams(), limits: PlanLimits = PlanLimits(),
                      options: ContinuousOptions = ContinuousOptions(),
                      reference: ReferenceOptions = ReferenceOptions()) -> Replan:
    """
    Take over from a running continuous plan at ``t_splice`` with a new path.

    Parameters
    ----------
    old : ContinuousTrajectory
        The plan running.
    t_splice : float
        Time on ``old``'s clock where the new plan takes over [s].
    vertices : array_like, shape (M, 2)
        The new path's points after the robot [m].
    params, limits, options, reference
        As :func:`~.continuous.plan_continuous`.

    Returns
    -------
    Replan

    Raises
    ------
    PathError, UnreachableError
        The new path cannot be planned even from rest (the message is the fresh plan's),
        or bad arguments (as :func:`~.splice.splice_continuous`).

    """
    try:
        return Replan(((0.0, splice_continuous(old, t_splice, vertices, params, limits,
                                               options, reference)),), 'spliced')
    except (PathError, UnreachableError) as exc:
        why = str(exc)
    s_keep, v_keep = _arc_and_speed(old, t_splice + options.preactuation_s)
    s_stop = (s_keep + _STOP_EXTRA_M
              + _STOP_MARGIN * v_keep * v_keep / (2.0 * options.max_accel_mps2))
    if s_stop < old.curve.length - _STOP_EXTRA_M:
        # the old curve itself, densely, up to the stop: the merge is the old curve
        ahead = old.curve.at(np.linspace(s_keep, s_stop, max(2, int((s_stop - s_keep) / 0.01))))
        try:
            brake = splice_continuous(old, t_splice, ahead[0], params, limits, options,
                                      reference)
        except (PathError, UnreachableError):
            brake = None
        if brake is not None:
            fresh = splice_continuous(brake, brake.duration, vertices, params, limits, options,
                                      reference)
            return Replan(((0.0, brake), (brake.duration, fresh)), 'braked', why)
    fresh = splice_continuous(old, old.duration, vertices, params, limits, options, reference)
    return Replan(((old.duration - t_splice, fresh),), 'after_end', why)
