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
Durations from limits: the shortest rest-to-rest swings of the planner that respect them.

Users give limits, not durations. :class:`PlanLimits` holds them (maximum swing, swing rate,
physical input, speed; shortest, longest or fixed duration; ROS parameters of the trajectory
generator). :func:`swings_within_limits` (behind
:meth:`GeometricPhasePlanner.plan_with_limits
<ros_sphere_robot.core.planner.geometric_phase.GeometricPhasePlanner.plan_with_limits>`) picks
the shortest duration that respects them and splits a move into several equal rest-to-rest
swings when one cannot fit in the maximum duration. A fixed duration per swing stays possible.

Conventions
-----------
Durations ``T`` are in seconds; a limit of zero means "no limit" (except ``max_swing_rad`` and
``min_duration_s``, always active). Feasibility is monotone in ``T`` (swing, rate, input and
speed all shrink as a swing slows down) and in the number of swings ``n``, which the
bisections rely on. Durations are chosen with the B(4, 4) swing; the optimised swing replaces
it at that duration when it respects the limits too. The functions here call the planner's
package-private building blocks (``_build``, ``_build_optimised``, ``_G``).
"""

from __future__ import annotations

from dataclasses import dataclass
import math
from typing import TYPE_CHECKING

from ros_sphere_robot.core.errors import InvalidInputError, ParameterError, UnreachableError
from ros_sphere_robot.core.parameters import check_fields, param
from ros_sphere_robot.core.planner.plan import RestToRestPlan
from ros_sphere_robot.core.planner.roots import brent_root

if TYPE_CHECKING:
    from ros_sphere_robot.core.planner.geometric_phase import GeometricPhasePlanner

__all__ = ['PlanLimits', 'swings_within_limits']


@dataclass(frozen=True)
class PlanLimits:
    """
    Limits from which the planner chooses swing durations (ROS parameters of the generator).

    A zero for ``max_torque_nm``, ``max_speed_mps``, ``max_swing_rate_rad_s`` or
    ``max_duration_s`` means "no limit";
    ``fixed_duration_s > 0`` imposes the duration of every swing (splitting into several swings
    still happens when one cannot reach or respect the limits).
    """

    max_swing_rad: float = param(1.2, unit='rad', low=0.01, high=math.pi,
                                 description='Maximum base swing |theta| (pendulum angle from '
                                             'the vertical).')
    max_torque_nm: float = param(0.0, unit='N m', low=0.0, high=1e4,
                                 description='Maximum |physical input| along a swing (the '
                                             'motor torque tau1; a force in N for a cart); 0: '
                                             'no limit.')
    max_speed_mps: float = param(0.0, unit='m/s', low=0.0, high=100.0,
                                 description='Maximum speed R |phi_dot| of the shell centre; '
                                             '0: no limit.')
    max_swing_rate_rad_s: float = param(0.0, unit='rad/s', low=0.0, high=1000.0,
                                        description='Maximum base rate |theta_dot| (the '
                                                    "pendulum's angular rate; a short move "
                                                    'is otherwise a fast swing); 0: no '
                                                    'limit.')
    min_duration_s: float = param(0.2, unit='s', low=0.01, high=100.0,
                                  description='Shortest swing duration considered.')
    max_duration_s: float = param(0.0, unit='s', low=0.0, high=1000.0,
                                  description='Longest duration of one swing; longer moves are '
                                              'split into equal swings; 0: no limit.')
    fixed_duration_s: float = param(0.0, unit='s', low=0.0, high=1000.0,
                                    description='Duration of every swing; 0: choose the '
                                                'shortest that respects the limits.')
    max_swings: int = param(32, unit='-', low=1, high=10000,
                            description='Most rest-to-rest swings one segment may be split '
                                        'into.')
    duration_resolution_s: float = param(1e-3, unit='s', low=1e-6, high=1.0,
                                         description='Resolution of the chosen duration.')

    def __post_init__(self) -> None:
        check_fields(self)
        if 0.0 < self.max_duration_s < self.min_duration_s:
            raise ParameterError(f'PlanLimits.max_duration_s = {self.max_duration_s} s is '
                                 f'below min_duration_s = {self.min_duration_s} s')


def _feasible(planner: GeometricPhasePlanner, phi: float, T: float,
              limits: PlanLimits) -> RestToRestPlan | None:
    """Return the B(4, 4) swing at ``T`` when it respects the limits (None: infeasible)."""
    try:
        plan = planner._build(phi, T, planner.solve_amplitude(phi, T))
    except UnreachableError:
        return None
    return plan if _within(plan, limits) else None


def _upgrade(planner: GeometricPhasePlanner, plan: RestToRestPlan,
             limits: PlanLimits) -> RestToRestPlan:
    """Return the optimised swing of a chosen B(4, 4) swing when it respects the limits."""
    if planner.shape != 'optimised' or plan.theta_m == 0.0:
        return plan
    better = planner._build_optimised(plan.phi_des, plan.duration, plan.theta_m)
    return better if better is not None and _within(better, limits) else plan


def _swing_bound(planner: GeometricPhasePlanner, y: float, max_swing: float,
                 t_lo: float) -> float | None:
    """Shortest T >= t_lo at which |theta_m| = max_swing reaches y (None: not bounding)."""
    m = min(max_swing, planner.amplitude_cap)

    def gap(T: float) -> float:
        return planner._G(m, T)[0] - y

    g_lo = gap(t_lo)
    if g_lo >= 0.0:
        T = t_lo
    else:
        lo, hi = t_lo, t_lo
        for _ in range(40):
            hi = 2.0 * hi
            g_hi = gap(hi)
            if g_hi >= 0.0:
                break
            lo, g_lo = hi, g_hi
        else:
            return None
        T = brent_root(gap, lo, hi, g_lo, g_hi, 1e-12) * (1.0 + 1e-9)
    # Only a bound when max_swing lies on the rising branch at that duration.
    return T if planner._G(m, T)[1] > 0.0 else None


def _shortest_feasible(planner: GeometricPhasePlanner, phi: float, limits: PlanLimits,
                       t_max: float, quantum: float) -> RestToRestPlan | None:
    """
    Shortest-duration feasible swing for ``phi`` with ``T <= t_max`` (inf: none).

    With ``quantum > 0`` the duration is the next multiple of it (``t_max`` is one):
    feasibility is monotone in ``T``, so the longer swing respects the limits too.
    """
    plan = _shortest_unquantised(planner, phi, limits, t_max)
    if plan is None or quantum <= 0.0:
        return plan
    T = quantum * math.ceil(plan.duration / quantum - 1e-9)
    return plan if T == plan.duration else _feasible(planner, phi, T, limits)


def _shortest_unquantised(planner: GeometricPhasePlanner, phi: float, limits: PlanLimits,
                          t_max: float) -> RestToRestPlan | None:
    """Shortest-duration feasible swing for ``phi`` with ``T <= t_max``, any duration."""
    lo = limits.min_duration_s
    # The swing limit alone gives the shortest duration in closed form (one scalar root):
    # the T at which the amplitude max_swing_rad produces exactly |phi|.
    t_swing = _swing_bound(planner, abs(phi), limits.max_swing_rad, lo)
    if t_swing is not None:
        lo = max(lo, min(t_swing, t_max))
    best = _feasible(planner, phi, lo, limits)
    if best is not None:
        return best
    hi = lo
    plan_hi = None
    while plan_hi is None:
        hi = min(2.0 * hi, t_max)
        plan_hi = _feasible(planner, phi, hi, limits)
        if plan_hi is None:
            if hi >= t_max:
                return None
            lo = hi
    # Bisection: lo infeasible, hi feasible (feasibility is monotone in T for these
    # limits: swing, input and speed all shrink as the swing slows down).
    while hi - lo > limits.duration_resolution_s:
        mid = 0.5 * (lo + hi)
        plan_mid = _feasible(planner, phi, mid, limits)
        if plan_mid is None:
            lo = mid
        else:
            hi, plan_hi = mid, plan_mid
    return plan_hi


def swings_within_limits(planner: GeometricPhasePlanner, phi_des: float, limits: PlanLimits,
                         quantum: float = 0.0) -> list[RestToRestPlan]:
    """
    Plan ``phi: 0 -> phi_des`` as the fewest, shortest rest-to-rest swings within limits.

    The search behind :meth:`GeometricPhasePlanner.plan_with_limits
    <ros_sphere_robot.core.planner.geometric_phase.GeometricPhasePlanner.plan_with_limits>`,
    which checks ``phi_des`` and ``limits`` first: one swing of the shortest duration that
    respects ``limits`` when possible (the swing limit alone is one scalar root in ``T``, the
    others bisection on ``T``); with ``max_duration_s`` or ``fixed_duration_s`` set and one
    swing unable to fit, the smallest count ``n`` of equal swings ``phi_des / n`` that fits
    (doubling then bisection on ``n``), each of the shortest admissible duration.

    Parameters
    ----------
    planner : GeometricPhasePlanner
        The planner (system, amplitude cap, shape).
    phi_des : float
        Fibre displacement [rad or m], finite.
    limits : PlanLimits
        The limits.
    quantum : float
        Chosen durations are multiples of this [s] (0: any); ``max_duration_s`` is rounded
        down to one, a ``fixed_duration_s`` is kept as given.

    Returns
    -------
    list of RestToRestPlan
        ``n >= 1`` identical swings; a zero move gives one rest swing of
        ``min_duration_s`` (or ``fixed_duration_s``).

    Raises
    ------
    InvalidInputError
        A negative or non-finite ``quantum``.
    UnreachableError
        When even ``max_swings`` swings cannot respect the limits, or the limits cannot be
        met by one swing of any duration.

    """
    fixed = limits.fixed_duration_s
    if phi_des == 0.0:
        T0 = fixed if fixed > 0.0 else limits.min_duration_s
        return [planner._build(0.0, T0, 0.0)]
    quantum = float(quantum)
    if not (math.isfinite(quantum) and quantum >= 0.0):
        raise InvalidInputError(f'quantum must be finite and >= 0, got {quantum!r}')
    t_max = limits.max_duration_s if limits.max_duration_s > 0.0 else math.inf
    if quantum > 0.0 and math.isfinite(t_max):
        t_max = quantum * math.floor(t_max / quantum + 1e-9)
    if fixed <= 0.0 and not math.isfinite(t_max):
        plan = _shortest_feasible(planner, phi_des, limits, t_max, quantum)
        if plan is not None:
            return [_upgrade(planner, plan, limits)]
    else:
        # Smallest swing count n whose swings phi_des / n fit at the longest admissible
        # duration (feasibility is monotone in n), by doubling then bisection.
        t_check = fixed if fixed > 0.0 else t_max
        n_max = limits.max_swings
        tried: dict[int, RestToRestPlan | None] = {}

        def fits(n: int) -> RestToRestPlan | None:
            if n not in tried:
                tried[n] = (_feasible(planner, phi_des / n, t_check, limits)
                            if fixed > 0.0 or t_check >= limits.min_duration_s else None)
            return tried[n]

        first = fits(1)
        n_ok: int | None = 1 if first is not None else None
        if n_ok is None:
            lo_n, hi_n = 1, 2
            while hi_n <= n_max and fits(hi_n) is None:
                lo_n, hi_n = hi_n, 2 * hi_n
            hi_n = min(hi_n, n_max)
            if hi_n > lo_n and fits(hi_n) is not None:
                while hi_n - lo_n > 1:
                    mid = (lo_n + hi_n) // 2
                    if fits(mid) is None:
                        lo_n = mid
                    else:
                        hi_n = mid
                n_ok = hi_n
        if n_ok is not None:
            phi = phi_des / n_ok
            plan = (fits(n_ok) if fixed > 0.0
                    else _shortest_feasible(planner, phi, limits, t_max, quantum))
            if plan is not None:
                return [_upgrade(planner, plan, limits)] * n_ok
    what = (f'fixed duration {fixed:.6g} s' if fixed > 0.0
            else f'maximum duration {t_max:.6g} s' if math.isfinite(t_max)
            else 'any duration')
    raise UnreachableError(
        f'{planner.system.name}: phi_des = {phi_des:.6g} {planner.system.fibre_unit} '
        f'cannot be planned within {limits.max_swings} swing(s) of {what} under the limits '
        f'(swing <= {limits.max_swing_rad:.6g} rad, input <= {limits.max_torque_nm:.6g}, '
        f'speed <= {limits.max_speed_mps:.6g} m/s; 0 = none); one swing of T = '
        f'{planner.shortest_duration(phi_des):.6g} s would reach it')


def _within(plan: RestToRestPlan, limits: PlanLimits) -> bool:
    """Whether a plan respects the swing, swing-rate, input and speed limits."""
    if plan.peak_swing > limits.max_swing_rad:
        return False
    if limits.max_swing_rate_rad_s > 0.0 \
            and plan.peak_swing_rate() > limits.max_swing_rate_rad_s:
        return False
    if limits.max_torque_nm > 0.0 or limits.max_speed_mps > 0.0:
        peak_input, peak_speed = plan.peaks()
        if limits.max_torque_nm > 0.0 and peak_input > limits.max_torque_nm:
            return False
        if limits.max_speed_mps > 0.0 and peak_speed > limits.max_speed_mps:
            return False
    return True
