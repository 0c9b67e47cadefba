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
The plans a robot follows, spliced in time: pieces of references on one absolute clock.

A :class:`TrajectorySchedule` holds pieces ``(start_ns, trajectory)``: each is a
:class:`~ros_sphere_robot.core.reference.Trajectory` (or any reference with its interface)
started at ``start_ns`` on the clock of the caller (integer nanoseconds; the trajectory
generator uses its node clock). A piece runs until the next one starts; a new plan replaces
everything from a *cut* on, and cuts fall on *rest points* (piece starts and segment ends), where
the robot is at rest, so the spliced reference is continuous. Before the first start the first
piece holds its initial rest with zero feedforward. Rest points are the trajectories'
``rest_times()`` (vertices and the ends of every swing): with swings of at most
``PlanLimits.max_duration_s``, the first rest point after any instant is at most that far
ahead, which bounds how long a new plan waits (docs/operation.md, "Preemption"). Time is an
argument everywhere: this is bookkeeping, no physics.
"""

from __future__ import annotations

from dataclasses import fields, replace

import numpy as np
from numpy.typing import NDArray

from ros_sphere_robot.core.reference import (ReferenceArrays, ReferenceSample, sample_times,
                                             Trajectory)

__all__ = ['TrajectorySchedule', 'sample_times']

_NS = 1_000_000_000


class TrajectorySchedule:
    """
    Pieces of references on an absolute clock (module docstring).

    Parameters
    ----------
    pieces : sequence of (int, Trajectory), optional
        ``(start_ns, trajectory)`` in increasing start order.

    """

    def __init__(self, pieces: list[tuple[int, Trajectory]] | None = None) -> None:
        self.pieces: list[tuple[int, Trajectory]] = list(pieces or [])

    def __bool__(self) -> bool:
        """Return whether there is any plan."""
        return bool(self.pieces)

    def copy(self) -> TrajectorySchedule:
        """Return a schedule with the same pieces (the trajectories are shared, immutable)."""
        return TrajectorySchedule(self.pieces)

    @property
    def end_ns(self) -> int:
        """Time the last piece ends (at rest) [ns]."""
        start, traj = self.pieces[-1]
        return start + int(round(traj.duration * _NS))

    def rest_points_ns(self) -> NDArray[np.int64]:
        """Return the absolute times of every rest point: piece starts, swing ends [ns]."""
        out: list[int] = []
        for i, (start, traj) in enumerate(self.pieces):
            stop = self.pieces[i + 1][0] if i + 1 < len(self.pieces) else None
            for tb in np.asarray(traj.rest_times(), dtype=float):
                t_ns = start + int(round(float(tb) * _NS))
                if stop is None or t_ns <= stop:
                    out.append(t_ns)
        return np.unique(np.asarray(out, dtype=np.int64))

    def cut_time_ns(self, earliest_ns: int) -> int:
        """Return the first rest point at or after ``earliest_ns`` (the end if none) [ns]."""
        rest = self.rest_points_ns()
        later = rest[rest >= earliest_ns]
        return int(later[0]) if later.size else self.end_ns

    def piece_at(self, t_ns: int) -> tuple[int, Trajectory]:
        """Return ``(start_ns, trajectory)`` of the piece running at ``t_ns``."""
        return self.pieces[int(self._piece_index(np.array([t_ns]))[0])]

    def sample_at(self, t_ns: int) -> ReferenceSample:
        """Return the reference at absolute time ``t_ns``."""
        i = self._piece_index(np.array([t_ns]))[0]
        start, traj = self.pieces[i]
        return traj.sample((t_ns - start) / _NS)  # before the start: rest, no torque

    def remaining_vertices(self, t_ns: int) -> NDArray[np.float64]:
        """
        Return the vertices still ahead at absolute time ``t_ns``, shape (M, 2) [m].

        The end of the segment under way at ``t_ns`` first, then every later vertex the
        schedule reaches: a piece's vertices up to where the next piece takes over (its start
        is a rest point of the piece before, already counted); empty once the schedule has
        ended. What a replan after an interruption (a safe stop) still has to visit.
        """
        if not self.pieces or t_ns >= self.end_ns:
            return np.zeros((0, 2))
        first = int(self._piece_index(np.array([t_ns]))[0])
        rest = []
        for i in range(first, len(self.pieces)):
            start, traj = self.pieces[i]
            stop = self.pieces[i + 1][0] if i + 1 < len(self.pieces) else None
            reached = start + np.round(np.asarray(traj.segment_boundaries, dtype=float)
                                       * _NS).astype(np.int64)
            keep = reached > t_ns
            keep[0] = False                  # a piece's start is the rest point before it
            if stop is not None:
                keep &= reached <= stop
            rest.append(np.asarray(traj.vertices, dtype=float)[keep])
        return np.concatenate(rest).reshape(-1, 2)

    def final_vertex(self) -> NDArray[np.float64]:
        """Return the last vertex of the schedule (its goal), shape (2,) [m]."""
        return np.asarray(self.pieces[-1][1].vertices, dtype=float)[-1].copy()

    def _piece_index(self, t_ns: NDArray[np.int64]) -> NDArray[np.int64]:
        starts = np.array([s for s, _ in self.pieces], dtype=np.int64)
        return np.clip(np.searchsorted(starts, t_ns, side='right') - 1, 0, len(starts) - 1)

    def delayed(self, by_ns: int) -> TrajectorySchedule:
        """Return the same plan started ``by_ns`` later (every piece shifted)."""
        return TrajectorySchedule([(start + by_ns, traj) for start, traj in self.pieces])

    def replace_after(self, cut_ns: int, start_ns: int, traj: Trajectory) -> None:
        """Drop every piece from ``cut_ns`` on and append ``traj`` starting at ``start_ns``."""
        self.pieces = [(s, t) for s, t in self.pieces if s < cut_ns] + [(start_ns, traj)]

    def sample(self, from_ns: int, rate_hz: float) -> ReferenceArrays:
        """
        Sample the schedule from ``from_ns`` to its end at ``rate_hz``.

        Parameters
        ----------
        from_ns : int
            First sample time [ns].
        rate_hz : float
            Sampling rate [Hz].

        Returns
        -------
        ReferenceArrays
            ``t`` is relative to ``from_ns`` [s]; ``segment`` counts segments across pieces.

        """
        ts = sample_times((self.end_ns - from_ns) / _NS, rate_hz)
        abs_ns = from_ns + np.round(ts * _NS).astype(np.int64)
        idx = self._piece_index(abs_ns)
        parts: list[ReferenceArrays] = []
        seg_offset = 0
        for i, (start, traj) in enumerate(self.pieces):
            mask = idx == i
            if np.any(mask):
                # Unclamped: before its start a piece holds rest with zero feedforward
                # (t = 0 itself is the first swing's torque jump).
                local = (abs_ns[mask] - start) / _NS
                s = traj.sample_many(local)
                parts.append(replace(s, segment=np.asarray(s.segment) + seg_offset))
            seg_offset += traj.n_segments
        merged = {f.name: np.concatenate([np.asarray(getattr(p, f.name)) for p in parts])
                  for f in fields(ReferenceArrays)}
        merged['t'] = ts
        return ReferenceArrays(**merged)
