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
Smooth contact curves through goal paths, and their time laws (the continuous mode's geometry).

:func:`round_corners` replaces each corner of a polyline by a G2 cubic Bezier curve;
:func:`fit_curve` smooths a (dense or sparse) path into a curvature-continuous
:class:`ContactCurve` (a quintic smoothing spline of the rounded path, through its end points);
:func:`time_law` gives the arc length as a smooth function of time under speed, tangential and
lateral acceleration limits, from rest to rest, never stopping in between.

Conventions
-----------
Floor frame REP 103, SI units. Arc length ``s`` [m] from the path's start, heading ``psi``
[rad] (unwrapped), signed curvature ``kappa`` [1/m] (positive: turning left), tables on a
uniform arc-length grid. Times from 0 at the start of the motion.
"""

from __future__ import annotations

from dataclasses import dataclass
import math

import numpy as np
from numpy.typing import ArrayLike, NDArray
from ros_sphere_robot.core.errors import InvalidInputError, PathError, UnreachableError
from ros_sphere_robot.core.model import SphereState
from ros_sphere_robot.core.paths import polyline_segments
from scipy.interpolate import splev, splprep
from scipy.ndimage import maximum_filter1d
from scipy.spatial import cKDTree

__all__ = ['ContactCurve', 'TimeLaw', 'round_corners', 'fit_curve', 'fit_table',
           'time_law']

FloatArray = NDArray[np.float64]
_END_WEIGHT = 1e3   # spline weight of a lead-in the curve follows closely
_EXTEND = 10        # straight extension beyond each end before the fit [fit spacings]
_END_CHORD = 3      # the end directions are those of the chords over this [fit spacings]


def round_corners(poly: FloatArray, corner_fraction: float, max_corner_m: float,
                  ds: float) -> tuple[FloatArray, FloatArray, FloatArray, FloatArray]:
    """
    Arc-length table of a polyline with G2 corners: s, position (n, 2), heading, curvature.

    Each corner P is replaced by the cubic Bezier (P - d t_in, P, P, P + d t_out), ``d`` the
    smaller of ``corner_fraction`` times the shorter adjacent segment and ``max_corner_m``: it
    is tangent to both lines and of zero curvature at its ends, so the curvature is
    continuous. ``ds`` [m] is the table's spacing (about).
    """
    _, lengths = polyline_segments(poly)
    m = len(poly)
    d = np.zeros(m)
    for k in range(1, m - 1):
        d[k] = min(corner_fraction * min(lengths[k - 1], lengths[k]), max_corner_m)
    pts, head, curv = [], [], []

    def add_line(a: FloatArray, b: FloatArray) -> None:
        L = float(np.hypot(*(b - a)))
        n = max(2, int(math.ceil(L / ds)) + 1)
        u = np.linspace(0.0, 1.0, n)
        pts.append(a + u[:, None] * (b - a))
        head.append(np.full(n, math.atan2(b[1] - a[1], b[0] - a[0])))
        curv.append(np.zeros(n))

    def add_corner(b0: FloatArray, p: FloatArray, b3: FloatArray) -> None:
        approx = float(np.hypot(*(p - b0)) + np.hypot(*(b3 - p)))
        n = max(9, int(math.ceil(approx / ds)) + 1)
        u = np.linspace(0.0, 1.0, n)[:, None]
        pos = (1 - u) ** 3 * b0 + 3 * u * (1 - u) * p + u ** 3 * b3
        d1 = -3 * (1 - u) ** 2 * b0 + 3 * (1 - 2 * u) * p + 3 * u ** 2 * b3
        d2 = 6 * (1 - u) * b0 - 6 * p + 6 * u * b3
        speed = np.hypot(d1[:, 0], d1[:, 1])
        pts.append(pos)
        head.append(np.arctan2(d1[:, 1], d1[:, 0]))
        curv.append((d1[:, 0] * d2[:, 1] - d1[:, 1] * d2[:, 0]) / speed ** 3)

    start = poly[0]
    for k in range(1, m):
        t_in = (poly[k] - poly[k - 1]) / lengths[k - 1]
        end = poly[k] - d[k] * t_in
        add_line(start, end)
        if 0 < k < m - 1 and d[k] > 0.0:
            t_out = (poly[k + 1] - poly[k]) / lengths[k]
            b3 = poly[k] + d[k] * t_out
            add_corner(end, poly[k], b3)
            start = b3
        else:
            start = end
    P = np.vstack(pts)
    psi = np.unwrap(np.concatenate(head))
    kap = np.concatenate(curv)
    keep = np.concatenate([[True], np.hypot(*np.diff(P, axis=0).T) > 1e-12])
    P, psi, kap = P[keep], psi[keep], kap[keep]
    s = np.concatenate([[0.0], np.cumsum(np.hypot(*np.diff(P, axis=0).T))])
    return s, P, psi, kap


def start_polyline(start_state: SphereState, vertices: ArrayLike) -> FloatArray:
    """
    Return the polyline ``[start position, vertices...]`` of a plan through a path, checked.

    Raises
    ------
    InvalidInputError
        ``start_state`` is not a :class:`~ros_sphere_robot.core.model.SphereState`.
    PathError
        Vertices not finite with shape (M >= 1, 2).

    """
    if not isinstance(start_state, SphereState):
        raise InvalidInputError(f'start_state must be a SphereState, got {type(start_state)}')
    pts = np.asarray(vertices, dtype=float)
    if pts.ndim != 2 or pts.shape[1] != 2 or not np.all(np.isfinite(pts)) or len(pts) == 0:
        raise PathError(f'vertices must be finite with shape (M >= 1, 2), got {pts.shape}')
    return np.vstack([start_state.position[None, :], pts])


def check_turn_radius(curve: ContactCurve, min_radius_m: float, what: str, hint: str) -> None:
    """
    Refuse a curve that turns tighter than ``min_radius_m`` (``continuous.min_turn_radius_m``).

    Raises
    ------
    PathError
        Naming ``what`` (the curve), the radius, where along it, the limit and ``hint``.

    """
    k_max = float(np.max(np.abs(curve.curvature)))
    if k_max * min_radius_m > 1.0:
        where = float(curve.s[int(np.argmax(np.abs(curve.curvature)))])
        raise PathError(f'{what} turns with radius {1.0 / k_max:.3g} m at {where:.3g} m along '
                        f'it, tighter than continuous.min_turn_radius_m = {min_radius_m} m; '
                        f'{hint}')


@dataclass(frozen=True)
class ContactCurve:
    """
    A curvature-continuous contact curve, tabulated on a uniform arc-length grid.

    Attributes
    ----------
    s : ndarray, shape (n,)
        Arc length, uniform from 0 to :attr:`length` [m].
    position : ndarray, shape (n, 2)
        Points of the curve [m].
    heading : ndarray, shape (n,)
        Unwrapped tangent direction [rad].
    curvature : ndarray, shape (n,)
        Signed curvature [1/m].
    deviation_m : float
        Largest distance of the input points from the curve [m].

    """

    s: FloatArray
    position: FloatArray
    heading: FloatArray
    curvature: FloatArray
    deviation_m: float

    @property
    def length(self) -> float:
        """Return the arc length of the curve [m]."""
        return float(self.s[-1])

    def at(self, s: FloatArray) -> tuple[FloatArray, FloatArray, FloatArray]:
        """
        Return position (n, 2), unit tangent (n, 2) and curvature (n,) at arc lengths ``s``.

        Outside [0, length] the curve is continued straight along its end tangents.
        """
        sc = np.clip(s, 0.0, self.length)
        psi = np.interp(sc, self.s, self.heading)
        tangent = np.column_stack([np.cos(psi), np.sin(psi)])
        pos = np.column_stack([np.interp(sc, self.s, self.position[:, 0]),
                               np.interp(sc, self.s, self.position[:, 1])])
        pos += (s - sc)[:, None] * tangent
        kappa = np.where(s == sc, np.interp(sc, self.s, self.curvature), 0.0)
        return pos, tangent, kappa


def fit_curve(poly: FloatArray, tolerance_m: float, corner_fraction: float,
              max_corner_m: float, ds: float = 1e-3) -> ContactCurve:
    """
    Fit a curvature-continuous curve through a path (its first and last points exactly).

    The polyline's corners are rounded (:func:`round_corners`; not those of a dense path, all
    below the fit's resolution), the result is resampled about every ``tolerance_m`` (at least
    5 mm) and fitted by a parametric quintic smoothing spline
    (FITPACK ``splprep``) whose RMS distance from those points is ``tolerance_m / 2``
    (:func:`fit_table`: its ends extended straight for the fit, then shifted onto the first
    and last points exactly). The curvature of a quintic spline is twice continuously
    differentiable, which the lean (a function of the acceleration) needs.

    Parameters
    ----------
    poly : ndarray, shape (M, 2)
        Path from the start point, finite, no zero-length segment [m].
    tolerance_m : float
        Smoothing tolerance [m].
    corner_fraction, max_corner_m : float
        Corner rounding, as :func:`round_corners`.
    ds : float
        Spacing of the returned tables [m].

    Returns
    -------
    ContactCurve

    Raises
    ------
    PathError
        Fewer than two points, a zero-length segment.

    """
    if len(poly) < 2:
        raise PathError('a contact curve needs at least two points')
    _, lengths = polyline_segments(poly)
    if np.any(lengths <= 1e-12):
        raise PathError('polyline has a zero-length segment; validate the path first')
    spacing = max(tolerance_m, 5e-3)
    inner = np.minimum(lengths[:-1], lengths[1:])
    if inner.size == 0 or min(corner_fraction * float(inner.max()), max_corner_m) < spacing:
        # a dense path: every corner is below the fit's resolution, the spline smooths them
        s_r = np.concatenate([[0.0], np.cumsum(lengths)])
        return fit_table(s_r, poly, poly[0], poly[-1], tolerance_m, ds, points=poly)
    s_r, p_r, _, _ = round_corners(poly, corner_fraction, max_corner_m, 1e-3)
    return fit_table(s_r, p_r, poly[0], poly[-1], tolerance_m, ds, points=poly)


def fit_table(s_r: FloatArray, p_r: FloatArray, start: FloatArray, end: FloatArray,
              tolerance_m: float, ds: float = 1e-3, points: FloatArray | None = None,
              lead_m: float = 0.0) -> ContactCurve:
    """
    Fit a curvature-continuous curve to a dense arc-length table (the second half of fitting).

    The table is resampled about every ``tolerance_m`` (at least 5 mm) and fitted by a
    parametric quintic smoothing spline (FITPACK ``splprep``) whose RMS distance from those
    points is ``tolerance_m / 2``, fitted with straight extensions beyond both ends (along
    their chords over 3 spacings, 10 spacings long: the spline's end effects, a hook of
    curvature, fall outside the part used); a linear shift along the arc length puts the
    curve's ends on ``start`` and ``end`` exactly (:func:`fit_curve` calls it on the rounded
    path). The points within ``lead_m`` of the start are weighted: the curve follows them
    closely (a plan spliced onto a moving reference keeps the
    old curve there).

    Parameters
    ----------
    s_r : ndarray, shape (n,)
        Arc length of the table, increasing from 0 [m].
    p_r : ndarray, shape (n, 2)
        Points of the table [m].
    start, end : ndarray, shape (2,)
        The points the curve starts and ends at exactly [m].
    tolerance_m : float
        Smoothing tolerance [m].
    ds : float
        Spacing of the returned tables [m].
    points : ndarray, shape (K, 2), optional
        Points whose largest distance from the curve is reported as ``deviation_m``
        (default: ``start`` and ``end``) [m].
    lead_m : float
        Length of the closely followed lead-in [m].

    Returns
    -------
    ContactCurve

    Raises
    ------
    PathError
        The smoothed path has a cusp.

    """
    spacing = max(tolerance_m, 5e-3)
    S = float(s_r[-1])
    # straight extensions beyond both ends, along the end directions: the spline's own end
    # behaviour (a hook of curvature) falls outside the part used
    ext = _EXTEND * spacing
    n_fit = max(8, int(math.ceil((S + 2.0 * ext) / spacing)) + 1)
    u = np.linspace(-ext, S + ext, n_fit)
    pts = np.column_stack([np.interp(u, s_r, p_r[:, 0]), np.interp(u, s_r, p_r[:, 1])])
    for side, sel in ((0, u < 0.0), (-1, u > S)):
        chord = min(_END_CHORD * spacing, S)
        there = np.array([np.interp(chord if side == 0 else S - chord, s_r, p_r[:, i])
                          for i in range(2)])
        direction = (p_r[side] - there) / np.hypot(*(p_r[side] - there))
        pts[sel] = p_r[side] + np.abs(u[sel] - (0.0 if side == 0 else S))[:, None] * direction
    w = np.ones(n_fit)
    if lead_m > 0.0:
        w[(u >= 0.0) & (u <= lead_m)] = _END_WEIGHT
    smooth = n_fit * (0.5 * tolerance_m) ** 2
    tck, _ = splprep([pts[:, 0], pts[:, 1]], u=u, w=w, k=5, s=smooth)
    n_eval = max(64, int(math.ceil(S / (0.25 * ds))) + 1)
    uu = np.linspace(0.0, S, n_eval)
    x, y = splev(uu, tck)
    dx, dy = splev(uu, tck, der=1)
    ddx, ddy = splev(uu, tck, der=2)
    # through the end points exactly: a shift linear in the parameter (derivatives included,
    # so that heading and curvature stay those of the tabulated points)
    d0, d1 = start - np.array([x[0], y[0]]), end - np.array([x[-1], y[-1]])
    x = x + (1.0 - uu / S) * d0[0] + (uu / S) * d1[0]
    y = y + (1.0 - uu / S) * d0[1] + (uu / S) * d1[1]
    dx = dx + (d1[0] - d0[0]) / S
    dy = dy + (d1[1] - d0[1]) / S
    speed = np.hypot(dx, dy)
    if np.min(speed) <= 1e-9:
        raise PathError('the smoothed path has a cusp; smooth or thin the path first')
    kappa_u = (dx * ddy - dy * ddx) / speed ** 3
    s_u = np.concatenate([[0.0], np.cumsum(0.5 * (speed[1:] + speed[:-1]) * np.diff(uu))])
    L = float(s_u[-1])
    n = max(2, int(math.ceil(L / ds)) + 1)
    s = np.linspace(0.0, L, n)
    pos = np.column_stack([np.interp(s, s_u, x), np.interp(s, s_u, y)])
    psi = np.unwrap(np.interp(s, s_u, np.unwrap(np.arctan2(dy, dx))))
    kappa = np.interp(s, s_u, kappa_u)
    deviation = _deviation(np.vstack([start, end]) if points is None else points, pos)
    return ContactCurve(s=s, position=pos, heading=psi, curvature=kappa,
                        deviation_m=deviation)


def _deviation(poly: FloatArray, pos: FloatArray) -> float:
    """Largest distance of the polyline's points from the tabulated curve [m]."""
    distance, _ = cKDTree(pos).query(poly)
    return float(np.max(distance))


def speed_passes(v_lim: FloatArray, v0: float, max_accel: float, ds: float) -> FloatArray:
    """
    Return the fastest speeds under ``v_lim`` from ``v0`` to rest, accelerations within limit.

    A forward pass from ``v0`` and a backward pass from rest at the end, each within
    ``max_accel`` [m/s^2] over the uniform arc step ``ds`` [m] (``v^2`` changes by at most
    ``2 a ds`` per step).
    """
    n = len(v_lim)
    v = np.empty(n)
    v[0] = v0
    two_a_ds = 2.0 * max_accel * ds
    for i in range(n - 1):
        v[i + 1] = min(v_lim[i + 1], math.sqrt(v[i] * v[i] + two_a_ds))
    v[-1] = 0.0
    for i in range(n - 1, 0, -1):
        v[i - 1] = min(v[i - 1], math.sqrt(v[i] * v[i] + two_a_ds))
    return v


@dataclass(frozen=True)
class TimeLaw:
    """
    Arc length along a curve as a function of time, on a uniform time grid.

    Attributes
    ----------
    dt : float
        Grid step [s].
    s, s_dot, s_ddot : ndarray, shape (n,)
        Arc length [m], speed [m/s] and tangential acceleration [m/s^2] at ``k dt``; rest at
        both ends.
    raw_speed : ndarray, shape (n - m + 1,)
        The speed before smoothing on the same grid (``s_dot`` is its convolution with an
        ``m``-sample window; a plan spliced on keeps it up to the splice) [m/s].

    """

    dt: float
    s: FloatArray
    s_dot: FloatArray
    s_ddot: FloatArray
    raw_speed: FloatArray

    @property
    def duration(self) -> float:
        """Return the duration of the motion [s]."""
        return self.dt * (len(self.s) - 1)


def time_law(curve: ContactCurve, max_speed: float, max_accel: float, max_lateral: float,
             window_s: float, dt: float) -> TimeLaw:
    """
    Plan the speed along a curve: rest to rest, within the limits, never stopping in between.

    The speed limit at ``s`` is ``min(max_speed, sqrt(max_lateral / |kappa|))`` with
    ``|kappa|`` the largest curvature within ``max_speed * window_s`` of ``s``; a forward and
    a backward pass under ``max_accel`` give the fastest speed profile under it (piecewise
    constant acceleration), which is then convolved in time with a Hann window of width
    ``window_s`` (mass 1: the arc length is kept, speed and acceleration stay within their
    bounds) so that the acceleration is continuously differentiable.

    Parameters
    ----------
    curve : ContactCurve
        The curve.
    max_speed, max_accel, max_lateral : float
        Limits [m/s, m/s^2, m/s^2], positive.
    window_s : float
        Smoothing window [s], positive.
    dt : float
        Time step of the result [s].

    Returns
    -------
    TimeLaw

    Raises
    ------
    UnreachableError
        The curve is too short to be sampled.

    """
    s = curve.s
    ds = float(s[1] - s[0])
    reach = max(1, int(math.ceil(max_speed * window_s / ds)))
    kap = maximum_filter1d(np.abs(curve.curvature), size=2 * reach + 1, mode='nearest')
    v_lim = np.minimum(max_speed, np.sqrt(max_lateral / np.maximum(kap, 1e-12)))
    v = speed_passes(v_lim, 0.0, max_accel, ds)
    v_mid = 0.5 * (v[1:] + v[:-1])
    if np.any(v_mid <= 0.0):
        raise UnreachableError('continuous mode: the curve is too short to be timed')
    t_s = np.concatenate([[0.0], np.cumsum(ds / v_mid)])
    grid = np.arange(int(math.ceil(t_s[-1] / dt)) + 1) * dt
    speed = np.interp(np.interp(grid, t_s, s), s, v)
    m = max(3, int(round(window_s / dt)) | 1)
    kernel = np.hanning(m + 2)[1:-1]
    kernel /= kernel.sum()
    sm = np.convolve(speed, kernel, mode='full')
    sm[0] = sm[-1] = 0.0
    arc = np.concatenate([[0.0], np.cumsum(0.5 * (sm[1:] + sm[:-1]) * dt)])
    scale = curve.length / arc[-1]
    arc *= scale
    sm *= scale
    acc = np.gradient(sm, dt)
    acc[0] = acc[-1] = 0.0
    return TimeLaw(dt=dt, s=arc, s_dot=sm, s_ddot=acc, raw_speed=speed * scale)
