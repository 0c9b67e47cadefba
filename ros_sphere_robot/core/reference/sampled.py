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
A reference rebuilt from fixed-rate samples (trajectory messages) by Hermite interpolation.

Conventions
-----------
As ``core/reference/samples.py``. The samples are a
:class:`~ros_sphere_robot.core.reference.samples.ReferenceArrays` with increasing times (at most
two equal: the left then the right limit of a jump). A sample whose ``|omega|`` and
``|q_dot|`` are below ``_REST_EPS`` is at rest: where a swing starts or ends, so it is taken to
carry the right limit of the jumping accelerations and torques. Outside the samples the
reference holds rest (before the first: its pose with zero torque, the pendulum hanging).
"""

from __future__ import annotations

import math

import numpy as np
from numpy.typing import ArrayLike, NDArray

from ros_sphere_robot.core.errors import InvalidInputError
from ros_sphere_robot.core.kinematics import (centre_velocities, quats_conjugate,
                                              quats_from_rotvecs, quats_multiply,
                                              quats_to_rotvecs)
from ros_sphere_robot.core.reference.samples import ReferenceArrays, ReferenceSample
from ros_sphere_robot.core.reference.trajectory import Trajectory

__all__ = ['SampledTrajectory']

FloatArray = NDArray[np.float64]
_REST_EPS = 1e-9  # rad/s: a sample with |omega| and |q_dot| below this is at rest


class SampledTrajectory:
    """
    A reference rebuilt from samples at a fixed rate (what trajectory messages carry).

    Interpolation between samples ``i`` and ``i + 1`` (``h = t[i+1] - t[i]``):

    * position: quintic Hermite from position, velocity ``R (omega_y, -omega_x)`` and
      acceleration ``R (omega_dot_y, -omega_dot_x)`` (the rolling constraint);
    * ``q``: quintic Hermite from ``q``, ``q_dot``, ``q_ddot``; ``q_dot`` and ``q_ddot`` its
      derivatives;
    * ``omega``: cubic Hermite from ``omega`` and ``omega_dot``; ``omega_dot`` its derivative;
    * orientation: ``exp(r(s)) R_i`` with ``r`` the cubic Hermite in rotation-vector space from
      ``r(0) = 0``, ``r(h) = log(R_{i+1} R_i^T)`` and end rates ``omega_i``,
      ``omega_{i+1} - r(h) x omega_{i+1} / 2`` (first-order inverse left Jacobian);
    * ``tau_ff``, ``residual``: linear; ``segment``: that of sample ``i``.

    Jumps of the accelerations and torques (at every swing start and end, where the robot is
    at rest): a sample at rest is taken to carry the right limit (what
    :meth:`Trajectory.sample_many` returns); the interval that ends there uses end values
    implied by lower-order interpolants instead (see ``_end_values``). At a time given twice
    (the left then the right limit, ``Trajectory.sample_rate(rate, split_jumps=True)``) the
    interval before uses the left sample and the interval after the right one, so the jumps
    are reproduced exactly.

    Parameters
    ----------
    arrays : ReferenceArrays
        Samples with increasing times (e.g. ``Trajectory.sample_rate(200.0)``).
    radius : float
        Shell radius R [m] (rolling constraint for the position derivatives).
    segment_boundaries : array_like, optional
        As :attr:`Trajectory.segment_boundaries`; default: the first time of each segment
        index, then the last time.

    Raises
    ------
    InvalidInputError
        No sample, decreasing or non-finite times, inconsistent shapes.

    """

    def __init__(self, arrays: ReferenceArrays, radius: float,
                 segment_boundaries: ArrayLike | None = None) -> None:
        t = np.asarray(arrays.t, dtype=float)
        n = t.size
        if n < 1 or t.ndim != 1:
            raise InvalidInputError('a sampled trajectory needs at least one sample')
        shapes = {'position': 2, 'quaternion': 4, 'omega': 3, 'omega_dot': 3, 'q': 2,
                  'q_dot': 2, 'q_ddot': 2, 'tau_ff': 2, 'residual': 3}
        for name, k in shapes.items():
            arr = np.asarray(getattr(arrays, name), dtype=float)
            if arr.shape != (n, k) or not np.all(np.isfinite(arr)):
                raise InvalidInputError(f'sampled trajectory: {name} must be finite with shape '
                                        f'({n}, {k}), got {arr.shape}')
        dt = np.diff(t)
        triple = np.any((dt[1:] == 0.0) & (dt[:-1] == 0.0))
        if not np.all(np.isfinite(t)) or np.any(dt < 0.0) or triple:
            raise InvalidInputError('sampled trajectory: times must be finite and increasing '
                                    '(at most two equal: the left and right limits of a jump)')
        if not (math.isfinite(radius) and radius > 0.0):
            raise InvalidInputError(f'radius must be positive, got {radius!r}')
        self.arrays = arrays
        self.radius = float(radius)
        self._t0 = float(t[0])
        self.duration = float(t[-1])
        seg = np.asarray(arrays.segment, dtype=np.int64)
        if segment_boundaries is None:
            change = np.flatnonzero(np.diff(seg) != 0) + 1
            bounds = np.concatenate([[t[0]], t[change], [t[-1]]])
        else:
            bounds = np.asarray(segment_boundaries, dtype=float)
        self.segment_boundaries = bounds
        quat = np.asarray(arrays.quaternion, dtype=float)
        quat = quat / np.linalg.norm(quat, axis=1, keepdims=True)
        # keep consecutive quaternions in one hemisphere
        flip = np.concatenate([[1.0], np.sign(np.einsum('ij,ij->i', quat[1:], quat[:-1]))])
        flip[flip == 0.0] = 1.0
        self._quat = quat * np.cumprod(flip)[:, None]
        if n > 1:
            rel = quats_multiply(self._quat[1:], quats_conjugate(self._quat[:-1]))
            self._delta = quats_to_rotvecs(rel)
        else:
            self._delta = np.zeros((0, 3))
        self._end_values(t)

    def _end_values(self, t: FloatArray) -> None:
        """
        Accelerations and torques at the end of every interval, as seen from inside it.

        A sample at rest (zero omega and q_dot) is where a swing starts or ends; it carries the
        right limit of the jumping accelerations and torques (``Trajectory.sample_many``'s
        default), which is wrong for the interval that ends there. Unless the left limit is
        given explicitly (a duplicated time), the end values of such an interval are replaced
        by those implied by the lower-order interpolants that do not need them: the quartic
        Hermite for ``q`` (from q, q_dot at both ends and q_ddot at the start), the quadratic
        for ``omega``, and a linear extrapolation of the torque from the previous interval.
        """
        A = self.arrays
        n = t.size
        self._omega_dot_end = np.asarray(A.omega_dot[1:], dtype=float).copy()
        self._q_ddot_end = np.asarray(A.q_ddot[1:], dtype=float).copy()
        self._tau_end = np.asarray(A.tau_ff[1:], dtype=float).copy()
        self._res_end = np.asarray(A.residual[1:], dtype=float).copy()
        if n < 2:
            return
        rest = ((np.abs(A.omega).max(axis=1) <= _REST_EPS)
                & (np.abs(A.q_dot).max(axis=1) <= _REST_EPS))
        dup_next = np.zeros(n, dtype=bool)
        dup_next[:-1] = t[1:] == t[:-1]
        suspect = np.flatnonzero(rest[1:] & ~dup_next[1:] & ~rest[:-1])
        for i in suspect:
            j = i + 1
            h = float(t[j] - t[i])
            if h <= 0.0:
                continue
            # quartic Hermite of q: its second derivative at the end
            D = A.q[j] - A.q[i] - A.q_dot[i] * h - 0.5 * A.q_ddot[i] * h * h
            E = (A.q_dot[j] - A.q_dot[i]) * h - A.q_ddot[i] * h * h
            self._q_ddot_end[i] = A.q_ddot[i] + (6.0 * E - 12.0 * D) / (h * h)
            # quadratic of omega: its derivative at the end
            self._omega_dot_end[i] = 2.0 * (A.omega[j] - A.omega[i]) / h - A.omega_dot[i]
            if i >= 1 and t[i] > t[i - 1]:
                k = h / float(t[i] - t[i - 1])
                self._tau_end[i] = A.tau_ff[i] + k * (A.tau_ff[i] - A.tau_ff[i - 1])
                self._res_end[i] = A.residual[i] + k * (A.residual[i] - A.residual[i - 1])
            else:
                self._tau_end[i] = A.tau_ff[i]
                self._res_end[i] = A.residual[i]

    def _velocity(self, omega: FloatArray) -> FloatArray:
        return centre_velocities(omega, self.radius)[:, :2]

    def sample_many(self, ts: ArrayLike) -> ReferenceArrays:
        """
        Return the interpolated references at times ``ts`` (rest outside the samples).

        Parameters
        ----------
        ts : array_like, shape (n,)
            Times [s].

        Returns
        -------
        ReferenceArrays
            Interpolated values; before the first sample, its pose with zero velocities,
            accelerations and torques (rest, pendulum hanging); after the last, the last
            sample with zero velocities and accelerations.

        """
        tt = np.atleast_1d(np.asarray(ts, dtype=float)).reshape(-1)
        if not np.all(np.isfinite(tt)):
            raise InvalidInputError('sample times must be finite')
        A = self.arrays
        t = A.t
        n = t.size
        if n == 1:
            i = np.zeros(tt.size, dtype=int)
            s = np.zeros(tt.size)
            h = np.ones(tt.size)
        else:
            i = np.clip(np.searchsorted(t, tt, side='right') - 1, 0, n - 2)
            h = t[i + 1] - t[i]
            zero = h <= 0.0  # only at a duplicated last time: take the right limit
            h = np.where(zero, 1.0, h)
            s = np.where(zero, 1.0, np.clip((tt - t[i]) / h, 0.0, 1.0))
        j = np.minimum(i + 1, n - 1)
        hh = h[:, None]
        ss = s[:, None]
        if n > 1:
            wd1, qdd1 = self._omega_dot_end[i], self._q_ddot_end[i]
            tau1, res1 = self._tau_end[i], self._res_end[i]
        else:
            wd1, qdd1, tau1, res1 = A.omega_dot[j], A.q_ddot[j], A.tau_ff[j], A.residual[j]
        v0, v1 = self._velocity(A.omega[i]), self._velocity(A.omega[j])
        a0, a1 = self._velocity(A.omega_dot[i]), self._velocity(wd1)
        pos, _ = _quintic(A.position[i], v0, a0, A.position[j], v1, a1, ss, hh)
        q, q_dot, q_ddot = _quintic(A.q[i], A.q_dot[i], A.q_ddot[i], A.q[j], A.q_dot[j],
                                    qdd1, ss, hh, second=True)
        omega, omega_dot = _cubic(A.omega[i], A.omega_dot[i], A.omega[j], wd1, ss, hh)
        if n > 1:
            delta = self._delta[i]
            w1 = A.omega[j] - 0.5 * np.cross(delta, A.omega[j])
            r, _ = _cubic(np.zeros_like(delta), A.omega[i], delta, w1, ss, hh)
            quat = quats_multiply(quats_from_rotvecs(r), self._quat[i])
        else:
            quat = self._quat[i].copy()

        tau = A.tau_ff[i] + ss * (tau1 - A.tau_ff[i])
        res = A.residual[i] + ss * (res1 - A.residual[i])
        seg = np.asarray(A.segment, dtype=np.int64)[i].copy()
        # at the last time: the last sample itself (the right limit there)
        last = tt == t[-1]
        if np.any(last) and n > 1:
            for name, arr in (('position', pos), ('q', q), ('omega', omega),
                              ('omega_dot', omega_dot), ('q_dot', q_dot), ('q_ddot', q_ddot),
                              ('tau_ff', tau), ('residual', res)):
                arr[last] = getattr(A, name)[n - 1]
            quat[last] = self._quat[n - 1]
        # hold rest outside the samples
        out_lo = tt < t[0]
        out_hi = tt > t[-1]
        for mask, k in ((out_lo, 0), (out_hi, n - 1)):
            if np.any(mask):
                pos[mask] = A.position[k]
                quat[mask] = self._quat[k]
                q[mask] = A.q[k]
                omega[mask] = 0.0
                omega_dot[mask] = 0.0
                q_dot[mask] = 0.0
                q_ddot[mask] = 0.0
                # before the start: the first sample carries the right limit of the first
                # swing's torque; at rest the hanging pendulum needs none
                tau[mask] = A.tau_ff[k] if k else 0.0
                res[mask] = A.residual[k] if k else 0.0
                seg[mask] = int(A.segment[k])
        quat /= np.linalg.norm(quat, axis=1, keepdims=True)
        return ReferenceArrays(t=tt.copy(), position=pos, quaternion=quat, omega=omega,
                               omega_dot=omega_dot, q=q, q_dot=q_dot, q_ddot=q_ddot, tau_ff=tau,
                               residual=res, segment=seg)

    def sample(self, t: float) -> ReferenceSample:
        """
        Return the interpolated reference at time ``t`` [s] (as :meth:`sample_many`).

        A scalar path (the controller calls it every tick): the same interpolants evaluated
        with Python floats for the weights, about 10x cheaper than a one-element
        :meth:`sample_many`.
        """
        t = float(t)
        if not math.isfinite(t):
            raise InvalidInputError('sample time must be finite')
        A = self.arrays
        times = A.t
        n = times.size
        if n == 1 or t < times[0] or t >= times[-1]:
            return self.sample_many(np.array([t])).at(0)
        i = min(max(int(np.searchsorted(times, t, side='right')) - 1, 0), n - 2)
        j = i + 1
        h = float(times[j] - times[i])
        if h <= 0.0:
            h, s = 1.0, 1.0
        else:
            s = min(max((t - float(times[i])) / h, 0.0), 1.0)
        R = self.radius
        w0, w1 = A.omega[i], A.omega[j]
        wd0, wd1 = A.omega_dot[i], self._omega_dot_end[i]
        pos, _ = _quintic(A.position[i], R * np.array([w0[1], -w0[0]]),
                          R * np.array([wd0[1], -wd0[0]]), A.position[j],
                          R * np.array([w1[1], -w1[0]]), R * np.array([wd1[1], -wd1[0]]), s, h)
        q, q_dot, q_ddot = _quintic(A.q[i], A.q_dot[i], A.q_ddot[i], A.q[j], A.q_dot[j],
                                    self._q_ddot_end[i], s, h, second=True)
        omega, omega_dot = _cubic(w0, wd0, w1, wd1, s, h)
        delta = self._delta[i]
        d = delta
        rate1 = w1 - 0.5 * np.array([d[1] * w1[2] - d[2] * w1[1], d[2] * w1[0] - d[0] * w1[2],
                                     d[0] * w1[1] - d[1] * w1[0]])
        r, _ = _cubic(np.zeros(3), w0, delta, rate1, s, h)
        quat = quats_multiply(quats_from_rotvecs(r[None, :]), self._quat[i][None, :])[0]
        quat /= math.sqrt(float(quat @ quat))
        return ReferenceSample(
            t=t, position=pos, quaternion=quat, omega=omega, omega_dot=omega_dot, q=q,
            q_dot=q_dot, q_ddot=q_ddot,
            tau_ff=A.tau_ff[i] + s * (self._tau_end[i] - A.tau_ff[i]),
            residual=A.residual[i] + s * (self._res_end[i] - A.residual[i]),
            segment=int(A.segment[i]))

    @classmethod
    def from_trajectory(cls, trajectory: Trajectory, rate_hz: float,
                        split_jumps: bool = False) -> SampledTrajectory:
        """Sample ``trajectory`` at ``rate_hz`` and rebuild it (what a message round trip does)."""
        return cls(trajectory.sample_rate(rate_hz, split_jumps), trajectory.params.shell_radius,
                   trajectory.segment_boundaries)


def _quintic(y0: FloatArray, v0: FloatArray, a0: FloatArray, y1: FloatArray, v1: FloatArray,
             a1: FloatArray, s: FloatArray, h: FloatArray,
             second: bool = False) -> tuple[FloatArray, ...]:
    """Quintic Hermite value, first (and second) time derivative at normalised times ``s``."""
    v0h, v1h = v0 * h, v1 * h
    a0h, a1h = a0 * h * h, a1 * h * h
    s2 = s * s
    s3 = s2 * s
    s4 = s3 * s
    s5 = s4 * s
    h00 = 1 - 10 * s3 + 15 * s4 - 6 * s5
    h10 = s - 6 * s3 + 8 * s4 - 3 * s5
    h20 = 0.5 * (s2 - 3 * s3 + 3 * s4 - s5)
    h01 = 10 * s3 - 15 * s4 + 6 * s5
    h11 = -4 * s3 + 7 * s4 - 3 * s5
    h21 = 0.5 * (s3 - 2 * s4 + s5)
    d00 = -30 * s2 + 60 * s3 - 30 * s4
    d10 = 1 - 18 * s2 + 32 * s3 - 15 * s4
    d20 = 0.5 * (2 * s - 9 * s2 + 12 * s3 - 5 * s4)
    d11 = -12 * s2 + 28 * s3 - 15 * s4
    d21 = 0.5 * (3 * s2 - 8 * s3 + 5 * s4)
    val = h00 * y0 + h10 * v0h + h20 * a0h + h01 * y1 + h11 * v1h + h21 * a1h
    der = (d00 * y0 + d10 * v0h + d20 * a0h - d00 * y1 + d11 * v1h + d21 * a1h) / h
    if not second:
        return val, der
    e00 = -60 * s + 180 * s2 - 120 * s3
    e10 = -36 * s + 96 * s2 - 60 * s3
    e20 = 0.5 * (2 - 18 * s + 36 * s2 - 20 * s3)
    e11 = -24 * s + 84 * s2 - 60 * s3
    e21 = 0.5 * (6 * s - 24 * s2 + 20 * s3)
    acc = (e00 * (y0 - y1) + e10 * v0h + e20 * a0h + e11 * v1h + e21 * a1h) / (h * h)
    return val, der, acc


def _cubic(y0: FloatArray, v0: FloatArray, y1: FloatArray, v1: FloatArray, s: FloatArray,
           h: FloatArray) -> tuple[FloatArray, FloatArray]:
    """Cubic Hermite value and time derivative at normalised times ``s`` (interval h)."""
    s2 = s * s
    s3 = s2 * s
    val = ((2 * s3 - 3 * s2 + 1) * y0 + (s3 - 2 * s2 + s) * h * v0 + (-2 * s3 + 3 * s2) * y1
           + (s3 - s2) * h * v1)
    der = ((6 * s2 - 6 * s) * (y0 - y1) / h + (3 * s2 - 4 * s + 1) * v0
           + (3 * s2 - 2 * s) * v1)
    return val, der
