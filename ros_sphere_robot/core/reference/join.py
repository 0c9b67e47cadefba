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
The curve of a splice: the old contact curve kept, then joined smoothly to a new path.

Used by :func:`~ros_sphere_robot.core.reference.splice.splice_continuous` (its module docstring
has the method): :func:`continue_curve` keeps the old curve's table up to a point, follows the
old curve for a lead-in (past its end on its osculating circle, :func:`old_at`), merges into
the new path by the quintic Hermite curve that matches position, heading and curvature at both
ends (:func:`_merge`), fits all that by a smoothing spline and blends from the old table into
it by a septic smoothstep, so that position, heading, curvature and its derivative are
continuous; :func:`check_turns` refuses a result tighter than the turn limit.

Conventions
-----------
As ``core/reference/curve.py``: arc lengths [m], headings [rad], curvatures [1/m].
"""

from __future__ import annotations

import math

import numpy as np
from numpy.typing import NDArray
from ros_sphere_robot.core.errors import PathError
from ros_sphere_robot.core.paths import polyline_segments
from ros_sphere_robot.core.reference.continuous import ContinuousOptions
from ros_sphere_robot.core.reference.curve import (check_turn_radius, ContactCurve, fit_table,
                                                   round_corners)

__all__ = ['LEAD_M', 'check_turns', 'continue_curve', 'old_at']

FloatArray = NDArray[np.float64]
_TWO_PI = 2.0 * math.pi
LEAD_M = 0.12        # lead-in along the old curve that the new spline follows [m]
_BLEND_M = 0.08      # blend from the old table to the new spline [m]
_MERGE_M = (0.25, 0.35, 0.5, 0.7, 1.0, 1.4, 2.0)   # merge lengths into the new path [m]
_SPEED_FACTORS = (0.6, 0.8, 1.0, 1.25, 1.5)   # merge's end speeds / chord tried
_MIN_GAP_M = 0.02    # new vertices this close to where the merge starts are dropped [m]


def check_turns(curve: ContactCurve, options: ContinuousOptions) -> None:
    """Refuse a curve tighter than ``options.min_turn_radius_m`` (as plan_continuous)."""
    check_turn_radius(curve, options.min_turn_radius_m, 'continuous mode (splice): the new path',
                      'smooth the path, let it start along the current heading, or plan from '
                      'rest')


def _smoothstep7(u: FloatArray) -> tuple[FloatArray, FloatArray, FloatArray]:
    """Septic smoothstep on [0, 1] and its first two derivatives (w' = w'' = w''' = 0 at ends)."""
    u2 = u * u
    u3 = u2 * u
    u4 = u3 * u
    w = u4 * (35.0 - 84.0 * u + 70.0 * u2 - 20.0 * u3)
    w1 = u3 * (140.0 - 420.0 * u + 420.0 * u2 - 140.0 * u3)
    w2 = u2 * (420.0 - 1680.0 * u + 2100.0 * u2 - 840.0 * u3)
    return w, w1, w2


def _rest_of_path(p_j: FloatArray, poly: FloatArray) -> FloatArray:
    """Return the new path from its point nearest ``p_j`` (that point first) to the goal."""
    a, b = poly[:-1], poly[1:]
    d = b - a
    L2 = np.einsum('ij,ij->i', d, d)
    u = np.clip(np.einsum('ij,ij->i', p_j - a, d) / np.maximum(L2, 1e-300), 0.0, 1.0)
    near = a + u[:, None] * d
    dist = np.hypot(*(near - p_j).T)
    # the first approach within 2 cm of the nearest (a path that crosses itself comes back)
    k = int(np.flatnonzero(dist <= float(np.min(dist)) + 0.02)[0])
    rest = poly[k + 1:]
    # vertices within a few centimetres of the start are merged into it (never the goal)
    while len(rest) > 1 and float(np.hypot(*(rest[0] - near[k]))) < _MIN_GAP_M:
        rest = rest[1:]
    gap = float(np.hypot(*(rest[-1] - near[k])))
    if gap < _MIN_GAP_M:
        raise PathError(f'continuous mode (splice): the new goal is {gap:.3g} m from where the '
                        f'robot is committed to be (the old path up to {LEAD_M} m after the '
                        f'first lead_s of motion); splice earlier or plan from rest')
    out = np.vstack([near[k], rest])
    _, lengths = polyline_segments(out)
    if np.any(lengths <= 1e-12):
        raise PathError('vertices have a zero-length segment; validate the path first')
    return out


def old_at(old: ContactCurve, s: FloatArray) -> tuple[FloatArray, FloatArray, FloatArray]:
    """
    Return position, tangent and curvature of ``old`` at ``s``, past its end on its last circle.

    Not the straight extension of :meth:`ContactCurve.at`: the curvature must not jump where a
    spliced plan rolls on through the old curve's end.
    """
    pos, tan, kap = old.at(np.minimum(s, old.length))
    past = s > old.length
    if np.any(past):
        k_end = float(old.curvature[-1])
        psi_end = float(old.heading[-1])
        sig = s[past] - old.length
        half = 0.5 * k_end * sig
        chord = sig * np.sinc(half / math.pi)          # sin(half) / half
        pos[past] = old.position[-1] + chord[:, None] * np.column_stack(
            [np.cos(psi_end + half), np.sin(psi_end + half)])
        tan[past] = np.column_stack([np.cos(psi_end + 2.0 * half),
                                     np.sin(psi_end + 2.0 * half)])
        kap[past] = k_end
    return pos, tan, kap


def _quintic_path(p0: FloatArray, v0: FloatArray, a0: FloatArray, p1: FloatArray,
                  v1: FloatArray, a1: FloatArray, u: FloatArray
                  ) -> tuple[FloatArray, FloatArray]:
    """Return points and curvature of the quintic Hermite curve with these end derivatives."""
    dp = p1 - p0
    coef = np.array([p0, v0, 0.5 * a0, 10.0 * dp - 6.0 * v0 - 4.0 * v1 - 1.5 * a0 + 0.5 * a1,
                     -15.0 * dp + 8.0 * v0 + 7.0 * v1 + 1.5 * a0 - a1,
                     6.0 * dp - 3.0 * v0 - 3.0 * v1 - 0.5 * a0 + 0.5 * a1])
    k = np.arange(6.0)
    powers = u[:, None] ** k
    pos = powers @ coef
    d1 = (powers[:, :5] * k[1:]) @ coef[1:]
    d2 = (powers[:, :4] * (k[2:] * k[1:5])) @ coef[2:]
    kap = (d1[:, 0] * d2[:, 1] - d1[:, 1] * d2[:, 0]) / np.hypot(d1[:, 0], d1[:, 1]) ** 3
    return pos, kap


def _merge(old: ContactCurve, s_j: float, s_q: FloatArray, p_q: FloatArray,
           options: ContinuousOptions) -> FloatArray:
    """
    Points (about every 0.5 mm) from the old curve at ``s_j`` into the new path, then it.

    The merge is the quintic Hermite curve from the old curve's point, heading and curvature
    at ``s_j`` to the new path's (``(s_q, p_q)``, corners rounded) at ``D`` along it: the
    shortest ``D`` of ``_MERGE_M`` (and end speeds ``_SPEED_FACTORS`` times the chord)
    whose peak curvature is within ``0.8 / min_turn_radius_m``, else the one with the least,
    refused when it turns tighter than ``min_turn_radius_m``.
    """
    pj, tj, kj = (v[0] for v in old_at(old, np.array([s_j])))
    nj = np.array([-tj[1], tj[0]])
    room = 0.9 * float(s_q[-1])
    u = np.linspace(0.0, 1.0, 201)
    tried: list[tuple[float, float, tuple[FloatArray, ...]]] = []
    for D in [D for D in _MERGE_M if D <= room] or [room]:
        pe = np.array([np.interp(D, s_q, p_q[:, 0]), np.interp(D, s_q, p_q[:, 1])])
        # heading and curvature of the new path at D, over +-2 cm (it is a rounded polyline)
        pa, pb = (np.array([np.interp(x, s_q, p_q[:, 0]), np.interp(x, s_q, p_q[:, 1])])
                  for x in (max(D - 0.02, 0.0), min(D + 0.02, float(s_q[-1]))))
        ta, tb = pe - pa, pb - pe
        te = (pb - pa) / float(np.hypot(*(pb - pa)))
        turn = math.atan2(float(ta[0] * tb[1] - ta[1] * tb[0]), float(ta @ tb))
        ke = turn / (0.5 * float(np.hypot(*ta) + np.hypot(*tb)))
        chord = float(np.hypot(*(pe - pj)))
        ne = np.array([-te[1], te[0]])
        for L in chord * np.array(_SPEED_FACTORS):
            args = (pj, L * tj, L * L * kj * nj, pe, L * te, L * L * ke * ne)
            tried.append((float(np.max(np.abs(_quintic_path(*args, u)[1]))), D, args))
        if min(item[0] for item in tried) * options.min_turn_radius_m <= 0.8:
            break
    k_max, D, args = min(tried, key=lambda item: item[0])
    if k_max * options.min_turn_radius_m > 1.0:
        raise PathError(f'continuous mode (splice): the new path cannot be joined from the '
                        f'motion the robot is committed to (the old path for lead_s and '
                        f'{LEAD_M} m more): the gentlest merge turns with radius '
                        f'{1.0 / k_max:.3g} m < continuous.min_turn_radius_m = '
                        f'{options.min_turn_radius_m} m; let the new path start along the '
                        f'current motion, or splice earlier')
    L = float(np.hypot(*args[1]))
    pos, _ = _quintic_path(*args, np.linspace(0.0, 1.0, max(3, int(math.ceil(L / 5e-4)) + 1)))
    return np.vstack([pos, p_q[s_q > D]])


def continue_curve(old: ContactCurve, s_keep: float, s_from: float, poly: FloatArray,
                   options: ContinuousOptions) -> tuple[ContactCurve, float]:
    """
    Build the new contact curve: the old table to ``s_keep``, a blend, a spline to the new path.

    Returns the curve and the old arc length of its start (a table point at or before
    ``s_from``) [m].
    """
    s_o = old.s
    ds = float(s_o[1] - s_o[0])
    ib = min(int(np.searchsorted(s_o, s_keep - 1e-12)), len(s_o) - 1)
    il = max(0, int(np.searchsorted(s_o, s_from, side='right')) - 1)
    s_b, s0 = float(s_o[ib]), float(s_o[il])
    n_lead = max(2, int(round(LEAD_M / ds)))
    p_lead, _, _ = old_at(old, s_b + ds * np.arange(n_lead + 1))
    s_j = s_b + n_lead * ds
    rest = _rest_of_path(p_lead[-1], poly)
    s_q, p_q, _, _ = round_corners(rest, options.corner_fraction, options.max_corner_m, 1e-3)
    p_m = _merge(old, s_j, s_q, p_q, options)
    p_r = np.vstack([p_lead, p_m[1:]])
    s_r = np.concatenate([[0.0], np.cumsum(np.hypot(*np.diff(p_r, axis=0).T))])
    fit = fit_table(s_r, p_r, p_lead[0], rest[-1], options.tolerance_m, ds,
                    points=rest[1:], lead_m=LEAD_M)
    # the blend: positions P = P_old + w (P_fit - P_old), derivatives analytic in sigma
    nb = max(2, int(round(_BLEND_M / ds)))
    L_b = nb * ds
    sig = ds * np.arange(nb + 1)
    po, to, ko = old_at(old, s_b + sig)
    pf, tf, kf = fit.at(sig)
    w, w1, w2 = _smoothstep7(sig / L_b)
    w1, w2 = w1 / L_b, w2 / (L_b * L_b)
    dp, dt = pf - po, tf - to
    no = np.column_stack([-to[:, 1], to[:, 0]])
    nf = np.column_stack([-tf[:, 1], tf[:, 0]])
    p = po + w[:, None] * dp
    p1 = to + w[:, None] * dt + w1[:, None] * dp
    p2 = (ko[:, None] * no + w[:, None] * (kf[:, None] * nf - ko[:, None] * no)
          + 2.0 * w1[:, None] * dt + w2[:, None] * dp)
    g = np.hypot(p1[:, 0], p1[:, 1])
    psi = np.unwrap(np.arctan2(p1[:, 1], p1[:, 0]))
    psi += _TWO_PI * round((float(old.heading[ib]) - psi[0]) / _TWO_PI)
    kap = (p1[:, 0] * p2[:, 1] - p1[:, 1] * p2[:, 0]) / g ** 3
    lam = np.concatenate([[0.0], np.cumsum(0.5 * (g[1:] + g[:-1]) * ds)])
    psi_f0 = float(np.interp(L_b, fit.s, fit.heading))
    fit_turn = _TWO_PI * round((float(psi[-1]) - psi_f0) / _TWO_PI)
    # the new part on a uniform arc grid from the old table's point s_b
    S_b = s_b - s0
    total = S_b + float(lam[-1]) + (fit.length - L_b)
    n_new = max(1, int(math.ceil((total - S_b) / ds - 1e-9)))
    grid = S_b + (total - S_b) * np.arange(1, n_new + 1) / n_new
    grid[-1] = total
    rel = grid - S_b
    inb = rel <= lam[-1]
    sf = np.minimum(L_b + rel[~inb] - float(lam[-1]), fit.length)
    pos = np.empty((n_new, 2))
    head = np.empty(n_new)
    curv = np.empty(n_new)
    pos[inb, 0] = np.interp(rel[inb], lam, p[:, 0])
    pos[inb, 1] = np.interp(rel[inb], lam, p[:, 1])
    head[inb] = np.interp(rel[inb], lam, psi)
    curv[inb] = np.interp(rel[inb], lam, kap)
    pos[~inb], _, curv[~inb] = fit.at(sf)
    head[~inb] = np.interp(sf, fit.s, fit.heading) + fit_turn
    return ContactCurve(s=np.concatenate([s_o[il:ib + 1] - s0, grid]),
                        position=np.vstack([old.position[il:ib + 1], pos]),
                        heading=np.concatenate([old.heading[il:ib + 1], head]),
                        curvature=np.concatenate([old.curvature[il:ib + 1], curv]),
                        deviation_m=fit.deviation_m), s0
