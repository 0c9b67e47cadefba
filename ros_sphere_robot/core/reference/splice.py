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
Replanning while moving: a continuous plan spliced onto a running one.

:func:`splice_continuous` returns a continuous-mode plan (:mod:`.continuous`) whose time 0 is
the old plan's time ``t_splice``, which starts in the old plan's state there (moving or not),
goes on without a stop and rolls through new vertices to rest at the last one. The caller keeps
the old reference before ``t_splice`` and the new one after it.

Why the lean sets the construction
----------------------------------
The lean is the bounded solution of a saddle: it answers a change of the centre acceleration
``exp(-w0 |dt|)`` ahead of it (w0 = 14.5 rad/s for the example robot). A new plan whose
acceleration differs from the old one's from ``t_splice + T`` on has, at ``t_splice``, a lean
(and lean rate) that differs by about ``exp(-w0 T)`` times the change: nothing can be changed
near the splice without a jump. So the new plan keeps the old motion exactly for ``T =
lead_s`` (default ``options.preactuation_s``: the splice then cuts the lean's precursor as
much as :func:`plan_continuous` cuts it at its start, a relative 7e-4 for 0.5 s), and only
then departs:

* **time law**: the raw (unsmoothed) speed is the old one up to the raw sample that the Hann
  window of ``m`` samples carries to ``t_splice + T`` (``t_keep = t_splice + T + window / 2``
  in the raw profile's own time), then a forward/backward pass from the old raw speed there,
  along the new curve, under the new limits. Deceleration from that speed is never asked
  harder than ``max_accel_mps2`` (the speed limits are raised to the braking curve from it),
  and a goal too close to stop at is refused. The smoothed speed is the old one exactly up to
  ``t_splice + T`` (the convolution is local) and the new part is scaled (a ramp over one
  window) so that the law ends exactly at the new curve's end;
* **curve** (``core/reference/join.py``): the old table exactly up to the arc reached at
  ``t_splice + T``; then a lead-in of 0.12 m along the old curve (past its end, on its
  osculating circle), a merge into the new path (the new vertices after the point nearest
  the lead-in's end, corners rounded as :func:`~.curve.fit_curve` does) and that path. The
  merge is the quintic Hermite curve that matches position, heading and curvature at both
  ends, over the shortest of a few merge lengths whose peak curvature is within
  ``0.8 / min_turn_radius_m`` (a path that cannot be joined from the committed motion is
  refused). All that is fitted by a quintic smoothing spline (:func:`~.curve.fit_table`, the
  lead-in weighted: it follows it to some 10 micrometres) and the table switches from the old
  curve to the spline by a septic smoothstep blend of positions over 0.08 m (w, w', w'',
  w''' zero at both ends): position, heading, curvature and its derivative are continuous.
  Heading and curvature of the blend come from its analytic derivatives (not from
  differences of tabulated points); the new part is tabulated on a uniform arc grid of about
  the old spacing;
* **lean**: :func:`~.continuous.lean_inversion` with the old lean one step before the first
  sample as left boundary (instead of the hanging pendulum): the lean goes on from the old one;
* **spin, orientation, gimbal**: the spin goes on from the old one (an impulse offset), the
  orientation is integrated from the old one, q1 is unwrapped next to the old q1 and the
  gimbal branch and 2 pi multiple of q2 are the old ones;
* torques, residual, limits and slow-downs (of the part after ``t_keep`` only) as
  :func:`plan_continuous`.

The new plan is sampled on the old plan's grid (its step and smoothing window are the old
ones, whatever ``options`` says): when ``t_splice`` falls between two samples, the first
sample (one step before) is replaced by the plan's own interpolated state at time 0.

When the robot is not moving between ``t_splice`` and ``t_splice + T`` (before the old motion
starts, or after it ends, the pendulum still settling) the heading is free: the new curve is
fitted afresh from the rest point and the new motion starts ``T`` after the splice, the lean
going on from the old one. At or after the old plan's end the robot is at rest: the result is
:func:`plan_continuous` from the old final state (its q carries the gimbal branch on).

Measured (``test/core/reference/test_splice.py``: the quarter circle spliced onto paths that
turn the other way, during the pre-actuation, mid-curve, on the line, braking into the old
end and while the pendulum settles; the example robot): position, velocity, acceleration,
quaternion and omega continuous to 5e-9 (interpolation rounding), q to 5e-7 rad; q_dot and
q_ddot jump by at most 1e-4 rad/s and 1e-4 rad/s^2, the torques by 6e-7 N m (1e-5 of the
plan's peak torque; plan_continuous's own start from rest has the same); residual ~1e-7
N m, as plan_continuous. Planning takes about 60 ms.

Conventions
-----------
As :mod:`.continuous`; the new plan's time 0 is the old one's ``t_splice``. Its ``curve`` and
``law`` begin a little before time 0 (a window of history, so that it can be spliced again):
``motion_start_s`` <= 0 is the time of the law's first sample, and ``starts_at_rest`` is
False (:meth:`~.continuous.ContinuousTrajectory.rest_times` has the end only). Its
``vertices`` are the old position at ``t_splice`` then the new vertices.
"""

from __future__ import annotations

from dataclasses import replace
import math

import numpy as np
from numpy.typing import ArrayLike, NDArray
from ros_sphere_robot.core.dynamics import CompiledDynamics
from ros_sphere_robot.core.errors import InvalidInputError, PathError, UnreachableError
from ros_sphere_robot.core.kinematics import pendulum_axis
from ros_sphere_robot.core.model import SphereParams, SphereState
from ros_sphere_robot.core.planner import PlanLimits
from ros_sphere_robot.core.reference.continuous import (_build, _check_limits, _SLOWDOWN,
                                                        _Start, ContinuousInfo,
                                                        ContinuousOptions,
                                                        ContinuousTrajectory, plan_continuous)
from ros_sphere_robot.core.reference.curve import (ContactCurve, fit_curve, speed_passes,
                                                   time_law, TimeLaw)
from ros_sphere_robot.core.reference.join import check_turns, continue_curve
from ros_sphere_robot.core.reference.options import ReferenceOptions
from ros_sphere_robot.core.reference.sampled import SampledTrajectory
from ros_sphere_robot.core.reference.samples import (ARRAY_FIELDS, ReferenceArrays,
                                                     ReferenceSample)
from scipy.ndimage import maximum_filter1d

__all__ = ['splice_continuous']

FloatArray = NDArray[np.float64]
_TWO_PI = 2.0 * math.pi
_GRID_TOL = 1e-6     # fraction of a step: a time this close to a grid time is on the grid


def splice_continuous(old: ContinuousTrajectory, t_splice: float, vertices: ArrayLike,
                      params: SphereParams = SphereParams(), limits: PlanLimits = PlanLimits(),
                      options: ContinuousOptions = ContinuousOptions(),
                      reference: ReferenceOptions = ReferenceOptions(),
                      lead_s: float | None = None) -> ContinuousTrajectory:
    """
    Plan a continuous reference that takes over from ``old`` at ``t_splice``, without a stop.

    The method is in the module docstring. The concatenation (``old`` before ``t_splice``,
    the result at ``t - t_splice`` after) is continuous in position, velocity, acceleration,
    orientation, omega, q and q_dot; q_ddot and the torques jump by a relative
    ``exp(-w0 lead_s)`` of the change of motion at most.

    Parameters
    ----------
    old : ContinuousTrajectory
        The running plan (from :func:`plan_continuous` or from this function).
    t_splice : float
        Time of the splice on ``old``'s clock, >= 0 [s]; the result's time 0.
    vertices : array_like, shape (M, 2)
        New path points, dense or sparse [m]; the last is reached exactly, at rest. Points the
        robot is already committed to pass (the first ``lead_s`` of motion and a lead-in) are
        skipped.
    params : SphereParams
        Robot model (the one ``old`` was planned with).
    limits : PlanLimits
        Lean, torque and speed limits.
    options : ContinuousOptions
        The mode's limits; ``sample_rate_hz`` and ``smoothing_window_s`` are ``old``'s
        (except from rest, at or after ``old.duration``).
    reference : ReferenceOptions
        Gimbal margin and rate limit.
    lead_s : float, optional
        Time the old motion is kept after ``t_splice`` (default ``options.preactuation_s``)
        [s].

    Returns
    -------
    ContinuousTrajectory
        Starts in ``old``'s state at ``t_splice``; ``info`` has the figures of the part from
        time 0 (``length_m`` is the rest of the path).

    Raises
    ------
    InvalidInputError
        ``old`` not a continuous plan, ``t_splice`` or ``lead_s`` negative or not finite,
        ``t_splice`` within two samples of the start of a spliced plan.
    PathError
        Mis-shaped or non-finite vertices, a zero-length segment, a curve tighter than
        ``options.min_turn_radius_m``, a goal where the robot is already committed to be.
    UnreachableError
        A goal too close to stop at, the gimbal near its singularity, or a limit still
        exceeded after the slow-downs.

    """
    if not isinstance(old, ContinuousTrajectory):
        raise InvalidInputError(f'old must be a ContinuousTrajectory, got {type(old).__name__}')
    try:
        t_s = float(t_splice)
    except (TypeError, ValueError):
        raise InvalidInputError(f't_splice must be a number [s], got {t_splice!r}') from None
    if not (math.isfinite(t_s) and t_s >= 0.0):
        raise InvalidInputError(f"t_splice must be finite and >= 0 s (on the old plan's "
                                f'clock), got {t_splice!r}')
    pts = np.asarray(vertices, dtype=float)
    if pts.ndim != 2 or pts.shape[1] != 2 or not np.all(np.isfinite(pts)) or len(pts) == 0:
        raise PathError(f'vertices must be finite with shape (M >= 1, 2), got {pts.shape}')
    lead = options.preactuation_s if lead_s is None else float(lead_s)
    if not (math.isfinite(lead) and 0.0 < lead <= 10.0):
        raise InvalidInputError(f'lead_s must be in (0, 10] s, got {lead_s!r}')
    if t_s >= old.duration:
        end = old.sample(old.duration)
        rest = SphereState(position=end.position, quaternion=end.quaternion, q=end.q)
        return plan_continuous(rest, pts, params, limits, options, reference)

    law = old.law
    h = law.dt
    m = len(law.s) - len(law.raw_speed) + 1
    # time of the old law's sample 0 (exact for a spliced plan; a fresh one is on its grid)
    tm = old.motion_start_s if not old.starts_at_rest else round(old.motion_start_s / h) * h
    x = (t_s - tm) / h
    k0 = math.floor(x + _GRID_TOL)
    frac = (x - k0) * h if x - k0 > _GRID_TOL else 0.0
    here = _grid_sample(old, tm + k0 * h, h, t_s)
    if here is None:   # t_splice >= 0 is never before a plan from rest: a broken plan
        raise InvalidInputError('old has no sample at its grid time before t_splice')
    before = _grid_sample(old, tm + (k0 - 1) * h, h, t_s)
    # before a plan from rest the pendulum hangs (its lean's boundary value)
    lean_before = (np.zeros(2) if before is None
                   else pendulum_axis(before.quaternion, before.q)[:2].copy())
    q_old = here.q
    branch = 1.0 if math.cos(float(q_old[1])) >= 0.0 else -1.0
    q2a = math.asin(math.sin(float(q_old[1])))
    q2b = q2a if branch > 0.0 else math.pi - q2a
    start = _Start(quaternion=here.quaternion, q=q_old, branch=branch,
                   q2_offset=_TWO_PI * round((float(q_old[1]) - q2b) / _TWO_PI),
                   spin=float(here.omega[2]), lean=lean_before)
    n_lead = int(math.ceil((lead + frac) / h - _GRID_TOL))
    j_keep = k0 + n_lead
    N = len(law.s)
    moving = (j_keep >= 0 and k0 <= N - 1
              and bool(np.any(law.s_dot[max(k0, 0):min(j_keep, N - 1) + 1] > 0.0)))
    p_now = old.sample(t_s).position
    poly = np.vstack([p_now[None, :], pts])
    model = CompiledDynamics(params)
    v_max = options.max_speed_mps
    if limits.max_speed_mps > 0.0:
        v_max = min(v_max, limits.max_speed_mps)
    a_t, a_n = options.max_accel_mps2, options.max_lateral_accel_mps2

    if moving:
        k_lo = max(0, k0 - m)
        curve, s_lo = continue_curve(old.curve, float(_padded(law.s, j_keep)),
                                     float(law.s[k_lo]), poly, options)
        first = k0 - k_lo
        motion_start = tm + k_lo * h - t_s
    else:
        curve = fit_curve(np.vstack([here.position[None, :], pts]), options.tolerance_m,
                          options.corner_fraction, options.max_corner_m)
        first = -n_lead
        motion_start = n_lead * h - frac
    check_turns(curve, options)

    over: list[str] = []
    for tries in range(options.slowdown_tries + 1):
        if moving:
            try:
                new_law = _continue_law(law, j_keep, k_lo, s_lo, m, curve, v_max, a_t, a_n)
            except UnreachableError:
                if not over:
                    raise
                # slower braking no longer stops in time: report what the slow-downs were for
                raise UnreachableError(
                    f'continuous mode (splice): {", ".join(over)} after {tries - 1} '
                    f'slow-downs of the new part (a slower one cannot stop at the goal); '
                    f'splice earlier, or let the new path start along the current motion'
                ) from None
        else:
            new_law = time_law(curve, v_max, a_t, a_n, options.smoothing_window_s, h)
        arrays, lam, c2, bounds = _build(start, poly, curve, new_law, first, params, options,
                                         model, t0=-frac)
        figures, over = _check_limits(arrays, lam, c2, h, limits, reference)
        if not over:
            break
        if tries == options.slowdown_tries:
            raise UnreachableError(f'continuous mode (splice): {", ".join(over)} after {tries} '
                                   f'slow-downs of the new part; lower the speed and '
                                   f'acceleration limits, or splice earlier')
        v_max *= _SLOWDOWN
        a_t *= _SLOWDOWN
        a_n *= _SLOWDOWN
    if frac > 0.0:
        arrays = _first_at_zero(arrays, params.shell_radius, bounds)
    bounds = np.maximum(bounds, 0.0)
    lean, torque, rate, c_min = figures
    law_t = motion_start + np.arange(len(new_law.s)) * h
    s_now = float(np.interp(0.0, law_t, new_law.s))
    rest_m = curve.length - s_now
    # slowest from the splice (from 5 % of the rest when it starts slowly) to 95 % of the rest
    lo = 0.0 if float(np.interp(0.0, law_t, new_law.s_dot)) > 0.01 else 0.05
    inner = ((law_t >= 0.0) & (new_law.s > s_now + lo * rest_m)
             & (new_law.s < s_now + 0.95 * rest_m))
    info = ContinuousInfo(
        duration_s=float(arrays.t[-1]), motion_s=motion_start + new_law.duration,
        length_m=rest_m, deviation_m=curve.deviation_m, max_lean_rad=lean,
        max_torque_nm=torque, max_gimbal_rate_rad_s=rate, min_gimbal_cos=c_min,
        max_residual_nm=float(np.max(np.abs(arrays.residual))),
        min_speed_mps=float(np.min(new_law.s_dot[inner])) if np.any(inner) else 0.0,
        slowdowns=tries)
    return ContinuousTrajectory(arrays, params.shell_radius, bounds, poly, curve, new_law,
                                motion_start, info, starts_at_rest=False)


def _grid_sample(old: ContinuousTrajectory, t: float, h: float,
                 t_s: float) -> ReferenceSample | None:
    """``old``'s sample at a time of its grid; None before a plan from rest (at rest there)."""
    times = old.arrays.t
    i = int(np.searchsorted(times, t - _GRID_TOL * h))
    if i < len(times) and abs(float(times[i]) - t) <= _GRID_TOL * h:
        return old.sample(float(times[i]))
    if i == 0 and old.starts_at_rest:
        return None
    raise InvalidInputError(f't_splice = {t_s:.6g} s is within two samples of the start of a '
                            f'spliced plan (its samples before time 0 are not kept); splice at '
                            f'{float(times[1]) + h:.6g} s or later')


def _padded(x: FloatArray, k: int) -> float:
    """``x[k]``, or ``x[-1]`` past the end."""
    return float(x[min(k, len(x) - 1)])


def _continue_law(law: TimeLaw, j_keep: int, k_lo: int, s_lo: float, m: int,
                  curve: ContactCurve, v_max: float, a_t: float, a_n: float) -> TimeLaw:
    """
    Continue the old time law after its raw sample ``j_keep`` by a pass along ``curve`` to rest.

    The result starts at the old law's sample ``k_lo``, arc lengths on ``curve`` (the old
    ones minus ``s_lo``).
    """
    h = law.dt
    n_keep = j_keep + 1
    raw = np.zeros(max(n_keep, len(law.raw_speed)))
    raw[:len(law.raw_speed)] = law.raw_speed
    v0 = float(raw[j_keep])
    # where the raw profile is: what it still travels, counted back from the old law's end
    s_r = float(law.s[-1]) - h * (0.5 * v0 + float(np.sum(raw[n_keep:]))) - s_lo
    s_end = curve.length
    ds = float(curve.s[-1] - curve.s[-2])
    if s_end - s_r < 2.0 * ds:
        raise UnreachableError(f'continuous mode (splice): the new goal is '
                               f'{s_end - s_r:.3g} m past where the robot is committed to be; '
                               f'splice earlier or plan from rest')
    n = int(math.ceil((s_end - s_r) / ds)) + 1
    s_g = np.linspace(s_r, s_end, n)
    ds_g = float(s_g[1] - s_g[0])
    reach = max(1, int(math.ceil(v_max * m * h / ds_g)))
    kap = maximum_filter1d(np.abs(np.interp(s_g, curve.s, curve.curvature)),
                           size=2 * reach + 1, mode='nearest')
    v_lim = np.minimum(v_max, np.sqrt(a_n / np.maximum(kap, 1e-12)))
    # no limit asks to brake from v0 harder than a_t
    v_lim = np.maximum(v_lim, np.sqrt(np.maximum(v0 * v0 - 2.0 * a_t * (s_g - s_r), 0.0)))
    v = speed_passes(v_lim, v0, a_t, ds_g)
    if v[0] < v0 * (1.0 - 1e-9):
        raise UnreachableError(f'continuous mode (splice): from {v0:.3g} m/s the robot cannot '
                               f'stop at the new goal {s_end - s_r:.3g} m ahead (at '
                               f'{a_t:.3g} m/s^2); splice earlier or give a goal further on')
    v_mid = 0.5 * (v[1:] + v[:-1])
    t_g = np.concatenate([[0.0], np.cumsum(ds_g / v_mid)])
    n_new = int(math.ceil(t_g[-1] / h))
    r_new = np.interp(np.interp(np.arange(1, n_new + 1) * h, t_g, s_g), s_g, v)
    ramp = np.minimum(1.0, np.arange(1, n_new + 1) / m) * r_new
    kernel = np.hanning(m + 2)[1:-1]
    kernel /= kernel.sum()

    def smoothed(tail: FloatArray, head: FloatArray) -> FloatArray:
        """Return the smoothed speed after j_keep of the raw ``head`` (to j_keep) + ``tail``."""
        lo = j_keep - m + 2
        r = np.concatenate([head, tail])
        seg = r[lo:] if lo >= 0 else np.concatenate([np.zeros(-lo), r])
        return np.convolve(seg, kernel)[n_keep - lo:]

    sm_a = smoothed(r_new, raw[:n_keep])
    sm_b = smoothed(ramp, np.zeros(n_keep))
    s_keep = _padded(law.s, j_keep) - s_lo
    sd_keep = _padded(law.s_dot, j_keep) if j_keep < len(law.s) else 0.0
    # the law ends on the curve's end: s_keep + h (sd_keep / 2 + sum(sm)) = s_end
    c = ((s_end - s_keep) / h - 0.5 * sd_keep - float(np.sum(sm_a))) / float(np.sum(sm_b))
    sm = sm_a + c * sm_b
    sm[-1] = 0.0
    kept = slice(k_lo, n_keep)
    s_dot_old = np.zeros(n_keep)
    s_dot_old[:min(n_keep, len(law.s))] = law.s_dot[:n_keep]
    s_old = np.full(n_keep, float(law.s[-1]))
    s_old[:min(n_keep, len(law.s))] = law.s[:n_keep]
    s_dd_old = np.zeros(n_keep)
    s_dd_old[:min(n_keep, len(law.s))] = law.s_ddot[:n_keep]
    s_dot = np.concatenate([s_dot_old[kept], sm])
    steps = 0.5 * (s_dot[n_keep - k_lo:] + s_dot[n_keep - k_lo - 1:-1]) * h
    s = np.concatenate([s_old[kept] - s_lo, s_keep + np.cumsum(steps)])
    s[-1] = s_end
    s_ddot = np.empty_like(s_dot)
    s_ddot[:n_keep - 1 - k_lo] = s_dd_old[k_lo:n_keep - 1]
    s_ddot[n_keep - 1 - k_lo:-1] = (s_dot[n_keep - k_lo:] - s_dot[n_keep - 2 - k_lo:-2]) / (2 * h)
    s_ddot[-1] = 0.0
    return TimeLaw(dt=h, s=s, s_dot=s_dot, s_ddot=s_ddot,
                   raw_speed=np.concatenate([raw[kept], r_new + c * ramp]))


def _first_at_zero(arrays: ReferenceArrays, radius: float,
                   bounds: FloatArray) -> ReferenceArrays:
    """Replace the first sample (before time 0) by the reference's own state at time 0."""
    at_zero = SampledTrajectory(arrays, radius, np.maximum(bounds, float(arrays.t[0])))
    s0 = at_zero.sample(0.0)
    out = {}
    for name in ARRAY_FIELDS:
        col = np.array(getattr(arrays, name), copy=True)
        col[0] = getattr(s0, name)
        out[name] = col
    out['t'][0] = 0.0
    return replace(arrays, **out)
