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
The analytic 3-D reference of a polyline rolled with rest at every vertex.

A :class:`Trajectory` is a timeline of rest-to-rest swings (``core/reference/swing.py``), each
along a straight segment; :func:`~ros_sphere_robot.core.reference.plan_polyline` builds it.
It evaluates the swings at any time, with the feedforward torques from the full model's
pendulum rows (``core/dynamics.py``) ``tau = H_po omega_dot + H_pp q_ddot + h_p``, and the
residual of the shell rows ``r = H_oo omega_dot + H_op q_ddot + h_o`` (~0 on straight
segments: the motion is exact).

Conventions
-----------
As ``core/reference/samples.py``: time from 0, rest held before 0 and after ``duration``;
``omega_dot``, ``q_ddot`` and ``tau_ff`` jump at the start and end of every swing, where
``side`` picks the right limit (default: the reference is right-continuous) or the left one.
Times within ``_TIME_EPS`` of a swing start or end are taken to be on it (sums of durations
round). Between swings (a dwell at a vertex, after the last) the reference rests at the end of
the previous swing.
"""

from __future__ import annotations

import math
from typing import Sequence

import numpy as np
from numpy.typing import ArrayLike, NDArray

from ros_sphere_robot.core.dynamics import CompiledDynamics
from ros_sphere_robot.core.errors import InvalidInputError
from ros_sphere_robot.core.model import SphereParams
from ros_sphere_robot.core.planner import RestToRestPlan
from ros_sphere_robot.core.reference.samples import (ARRAY_FIELDS, merge_arrays,
                                                     ReferenceArrays, ReferenceSample,
                                                     sample_times)
from ros_sphere_robot.core.reference.swing import Swing, swing_state

__all__ = ['Trajectory']

FloatArray = NDArray[np.float64]
_TIME_EPS = 1e-9  # s: times this close to a swing start or end are taken to be on it


class Trajectory:
    """
    Analytic 3-D reference along a polyline with rest at the vertices.

    Build it with :func:`~ros_sphere_robot.core.reference.plan_polyline` or
    :func:`~ros_sphere_robot.core.orientation.plan_to_pose`.

    Attributes
    ----------
    duration : float
        Total duration [s] (time starts at 0).
    segment_boundaries : ndarray, shape (K + 1,)
        Start time of each segment, then the end time [s].
    vertices : ndarray, shape (K + 1, 2)
        Polyline vertices, the start first [m].
    vertex_quaternions : ndarray, shape (K + 1, 4)
        Shell orientation at each vertex (x, y, z, w).
    params : SphereParams
        Model the torques were computed with.

    """

    def __init__(self, params: SphereParams, vertices: FloatArray, vertex_quaternions: FloatArray,
                 swings: Sequence[Swing], segment_boundaries: FloatArray, start_q: FloatArray,
                 end_q: FloatArray) -> None:
        self.params = params
        self.vertices = vertices
        self.vertex_quaternions = vertex_quaternions
        self._swings = list(swings)
        self.segment_boundaries = segment_boundaries
        self.duration = float(segment_boundaries[-1])
        self._starts = np.array([sw.t0 for sw in self._swings])
        self._start_q = start_q
        self._end_q = end_q
        self._model = CompiledDynamics(params)
        self._rest_tau = [self._static_torque(vertices[0], vertex_quaternions[0], start_q),
                          self._static_torque(vertices[-1], vertex_quaternions[-1], end_q)]

    @property
    def n_segments(self) -> int:
        """Return the number of straight segments."""
        return int(self.vertices.shape[0] - 1)

    @property
    def n_swings(self) -> int:
        """Return the number of rest-to-rest swings (a segment may be split into several)."""
        return len(self._swings)

    @property
    def plans(self) -> tuple[RestToRestPlan, ...]:
        """Return the hoop-pendulum plan of every swing, in order (shape, cost, duration)."""
        return tuple(sw.plan for sw in self._swings)

    def _static_torque(self, xy: FloatArray, quat: FloatArray,
                       q: FloatArray) -> tuple[FloatArray, FloatArray]:
        x = np.concatenate([xy, quat, np.zeros(3), q, np.zeros(2)])
        H, h = self._model.blocks(x)
        return h[3:].copy(), h[:3].copy()

    def _rest(self, ts: FloatArray, end: bool) -> ReferenceArrays:
        n = ts.shape[0]
        k = -1 if end else 0
        q = self._end_q if end else self._start_q
        tau, res = self._rest_tau[1 if end else 0]
        z2, z3 = np.zeros((n, 2)), np.zeros((n, 3))
        seg = max(self.n_segments - 1, 0) if end else 0
        return ReferenceArrays(
            t=ts.copy(), position=np.tile(self.vertices[k], (n, 1)),
            quaternion=np.tile(self.vertex_quaternions[k], (n, 1)), omega=z3, omega_dot=z3.copy(),
            q=np.tile(q, (n, 1)), q_dot=z2, q_ddot=z2.copy(), tau_ff=np.tile(tau, (n, 1)),
            residual=np.tile(res, (n, 1)), segment=np.full(n, seg, dtype=np.int64))

    def _swing_arrays(self, sw: Swing, ts: FloatArray, tl: FloatArray) -> ReferenceArrays:
        """Evaluate swing ``sw`` at local times ``tl`` (stamped ``ts``; rest beyond [0, T])."""
        pos, quat, omega, omega_dot, q, q_dot, q_ddot = swing_state(sw, tl,
                                                                    self.params.shell_radius)
        n = ts.shape[0]
        states = np.ascontiguousarray(np.concatenate([pos, quat, omega, q, q_dot], axis=1))
        Hs = np.empty((n, 5, 5))
        hs = np.empty((n, 5))
        blocks_into = self._model.blocks_into
        for i in range(n):
            blocks_into(states[i], Hs[i], hs[i])
        out = np.einsum('nij,nj->ni', Hs, np.concatenate([omega_dot, q_ddot], axis=1)) + hs
        res = out[:, :3]
        tau = out[:, 3:]
        return ReferenceArrays(t=ts.copy(), position=pos, quaternion=quat, omega=omega,
                               omega_dot=omega_dot, q=q, q_dot=q_dot, q_ddot=q_ddot, tau_ff=tau,
                               residual=res, segment=np.full(n, sw.segment, dtype=np.int64))

    def sample_many(self, ts: ArrayLike, side: str = 'right') -> ReferenceArrays:
        """
        Return the references at times ``ts`` (vectorised).

        Parameters
        ----------
        ts : array_like, shape (n,)
            Times from the start [s] (any order; rest is held outside ``[0, duration]``).
        side : {'right', 'left'}
            Which limit to return where ``omega_dot``, ``q_ddot`` and ``tau_ff`` jump (the
            start and end of every swing): ``'right'`` (default, the values just after: the
            reference is right-continuous) or ``'left'`` (just before). Elsewhere both agree.

        Returns
        -------
        ReferenceArrays
            Arrays of length n, in the order of ``ts``.

        Raises
        ------
        InvalidInputError
            Non-finite times or an unknown ``side``.

        """
        if side not in ('right', 'left'):
            raise InvalidInputError(f"side must be 'right' or 'left', got {side!r}")
        tt = np.atleast_1d(np.asarray(ts, dtype=float)).reshape(-1)
        if not np.all(np.isfinite(tt)):
            raise InvalidInputError('sample times must be finite')
        n = tt.size
        if not self._swings or n == 0:
            return self._rest(tt, end=False)
        parts: list[tuple[NDArray[np.int64], ReferenceArrays]] = []
        # the swing in progress (right: started at or before t; left: strictly before t);
        # past its end, a swing holds rest at its end vertex (its plan holds phi_end)
        which = np.searchsorted(self._starts, tt + (_TIME_EPS if side == 'right' else -_TIME_EPS),
                                side=side) - 1
        before = which < 0
        if np.any(before):
            sel = np.flatnonzero(before)
            parts.append((sel, self._rest(tt[sel], end=False)))
        for k in np.unique(which[~before]):
            sel = np.flatnonzero(which == k)
            sw = self._swings[int(k)]
            T = sw.plan.duration
            # times within 1 ns of the swing end count as the end (sums of durations round)
            tl = np.clip(tt[sel] - sw.t0, 0.0, None)
            tl = np.where(np.abs(tl - T) <= _TIME_EPS, T, tl)
            rest = tl >= T if side == 'right' else tl > T
            parts.append((sel, self._swing_arrays(sw, tt[sel], np.where(rest, T + 1.0, tl))))
        return merge_arrays(n, parts)

    def sample(self, t: float, side: str = 'right') -> ReferenceSample:
        """
        Return the reference at time ``t`` [s] (rest before 0 and after ``duration``).

        Same values as :meth:`sample_many`; inside a swing a scalar path (the controller
        calls it every tick) avoids the vectorised bookkeeping.
        """
        t = float(t)
        if side not in ('right', 'left') or not math.isfinite(t) or not self._swings:
            return self.sample_many(np.array([t]), side).at(0)
        shift = _TIME_EPS if side == 'right' else -_TIME_EPS
        k = int(np.searchsorted(self._starts, t + shift, side=side)) - 1
        if k < 0:
            return self.sample_many(np.array([t]), side).at(0)
        sw = self._swings[k]
        T = sw.plan.duration
        tl = max(t - sw.t0, 0.0)
        if abs(tl - T) <= _TIME_EPS:
            tl = T
        if (tl >= T) if side == 'right' else (tl > T):
            return self.sample_many(np.array([t]), side).at(0)
        pos, quat, omega, omega_dot, q, q_dot, q_ddot = (
            a[0] for a in swing_state(sw, np.array([tl]), self.params.shell_radius))
        x = np.concatenate([pos, quat, omega, q, q_dot])
        H = np.empty((5, 5))
        h = np.empty(5)
        self._model.blocks_into(x, H, h)
        out = H @ np.concatenate([omega_dot, q_ddot]) + h
        return ReferenceSample(t=t, position=pos, quaternion=quat, omega=omega,
                               omega_dot=omega_dot, q=q, q_dot=q_dot, q_ddot=q_ddot,
                               tau_ff=out[3:], residual=out[:3], segment=sw.segment)

    def rest_times(self) -> FloatArray:
        """
        Return the times the reference is at rest: segment boundaries and every swing's ends.

        Every swing is rest-to-rest (pendulum hanging, shell still), so a long segment split
        into several swings (``PlanLimits.max_duration_s``) has rest points inside it: a new
        plan may start there exactly, as at a vertex [s].
        """
        return np.unique(np.concatenate([np.asarray(self.segment_boundaries, dtype=float),
                                         self.jump_times()]))

    def jump_times(self) -> FloatArray:
        """Return the times where accelerations and torques jump (swing starts and ends) [s]."""
        if not self._swings:
            return np.zeros(0)
        ends = np.array([sw.t1 for sw in self._swings])
        return np.unique(np.concatenate([self._starts, ends]))

    def sample_rate(self, rate_hz: float, split_jumps: bool = False) -> ReferenceArrays:
        """
        Return samples at ``rate_hz`` from 0 to ``duration`` (both ends included).

        Parameters
        ----------
        rate_hz : float
            Sample rate [Hz].
        split_jumps : bool
            At every swing start and end (where the accelerations and torques jump) emit two
            samples with the same time, the left limit first, then the right limit, so that
            :class:`SampledTrajectory` reproduces the jumps exactly. Default False: a uniform,
            strictly increasing grid (valid ``time_from_start`` of trajectory messages), with
            the right limit at a jump. Jump times are on the grid when
            ``ReferenceOptions.time_quantum_s`` is a multiple of ``1 / rate_hz``.

        Returns
        -------
        ReferenceArrays
            Strictly increasing times (non-decreasing with ``split_jumps``).

        """
        ts = sample_times(self.duration, rate_hz)
        jumps = self.jump_times()
        if not split_jumps or jumps.size == 0:
            return self.sample_many(ts)
        tol = 1e-9 / rate_hz
        # snap grid points onto jump times (rounding), then add the jumps not on the grid
        near = np.searchsorted(jumps, ts)
        for j in (np.maximum(near - 1, 0), np.minimum(near, len(jumps) - 1)):
            hit = np.abs(ts - jumps[j]) <= tol
            ts[hit] = jumps[j][hit]
        ts = np.unique(np.concatenate([ts, jumps]))
        is_jump = np.isin(ts, jumps)
        right = self.sample_many(ts, 'right')
        left = self.sample_many(ts[is_jump], 'left')
        order = np.concatenate([np.arange(len(ts)), np.flatnonzero(is_jump)]).astype(float)
        order[len(ts):] -= 0.5  # left limits just before their right limits
        perm = np.argsort(order, kind='stable')
        return ReferenceArrays(**{name: np.concatenate([getattr(right, name),
                                                        getattr(left, name)])[perm]
                                  for name in ARRAY_FIELDS})
