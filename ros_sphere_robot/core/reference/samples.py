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
What a reference gives: one sample, many samples, the source protocol, the sample grid.

Every generator of :mod:`ros_sphere_robot.core.reference` returns a :class:`ReferenceSource`
(``duration``, ``segment_boundaries``, ``sample(t)``, ``sample_many(ts)``) whose samples are
:class:`ReferenceSample` (one time) or :class:`ReferenceArrays` (many times, the vectorised
form); :func:`sample_times` is the fixed-rate grid that trajectory messages carry.

Conventions
-----------
Floor frame REP 103, SI units, quaternions (x, y, z, w) shell -> floor, ``omega`` in floor
axes, state layout of ``core/model.py``. Time ``t`` [s] runs from 0 at the start of the
trajectory (nodes add their own stamp). Before 0 and after ``duration`` a reference holds rest
(zero velocities and accelerations, the static torque). Positions, orientations, velocities
and ``q``, ``q_dot`` are continuous; ``omega_dot``, ``q_ddot`` and ``tau_ff`` may jump (at the
start and end of every swing of a polyline reference: the planner's ``theta_ddot`` is non-zero
at rest ends, as in the minimum-effort solution).
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Protocol

import numpy as np
from numpy.typing import ArrayLike, NDArray

from ros_sphere_robot.core.errors import InvalidInputError
from ros_sphere_robot.core.model import SphereState

__all__ = ['ReferenceSample', 'ReferenceArrays', 'ReferenceSource', 'sample_times',
           'ARRAY_FIELDS', 'merge_arrays']

FloatArray = NDArray[np.float64]


@dataclass(frozen=True)
class ReferenceSample:
    """
    The reference at one time.

    Attributes
    ----------
    t : float
        Time from the start of the trajectory [s].
    position : ndarray, shape (2,)
        Shell centre (x, y) [m].
    quaternion : ndarray, shape (4,)
        Shell orientation (x, y, z, w).
    omega, omega_dot : ndarray, shape (3,)
        Shell angular velocity [rad/s] and acceleration [rad/s^2], floor axes.
    q, q_dot, q_ddot : ndarray, shape (2,)
        Gimbal angles [rad], rates [rad/s], accelerations [rad/s^2].
    tau_ff : ndarray, shape (2,)
        Feedforward gimbal torques (tau1, tau2) [N m].
    residual : ndarray, shape (3,)
        Residual of the shell equations (moment about the contact point) [N m]; ~0 for an
        exactly feasible motion.
    segment : int
        Index of the polyline segment (0 before the start, the last after the end).

    """

    t: float
    position: FloatArray
    quaternion: FloatArray
    omega: FloatArray
    omega_dot: FloatArray
    q: FloatArray
    q_dot: FloatArray
    q_ddot: FloatArray
    tau_ff: FloatArray
    residual: FloatArray
    segment: int

    def state_array(self) -> FloatArray:
        """Return the 13-element reference state (layout in ``core/model.py``)."""
        return np.concatenate([self.position, self.quaternion, self.omega, self.q, self.q_dot])

    def to_state(self) -> SphereState:
        """Return the reference state as a :class:`SphereState`."""
        return SphereState.from_array(self.state_array())


@dataclass(frozen=True)
class ReferenceArrays:
    """
    References at ``n`` times (the vectorised form of :class:`ReferenceSample`).

    Attributes
    ----------
    t : ndarray, shape (n,)
        Times [s].
    position : ndarray, shape (n, 2)
    quaternion : ndarray, shape (n, 4)
    omega, omega_dot : ndarray, shape (n, 3)
    q, q_dot, q_ddot, tau_ff : ndarray, shape (n, 2)
    residual : ndarray, shape (n, 3)
    segment : ndarray of int, shape (n,)
        As the fields of :class:`ReferenceSample`.

    """

    t: FloatArray
    position: FloatArray
    quaternion: FloatArray
    omega: FloatArray
    omega_dot: FloatArray
    q: FloatArray
    q_dot: FloatArray
    q_ddot: FloatArray
    tau_ff: FloatArray
    residual: FloatArray
    segment: NDArray[np.int64]

    def __len__(self) -> int:
        return int(self.t.shape[0])

    def at(self, i: int) -> ReferenceSample:
        """Return sample ``i`` as a :class:`ReferenceSample`."""
        return ReferenceSample(t=float(self.t[i]), position=self.position[i].copy(),
                               quaternion=self.quaternion[i].copy(),
                               omega=self.omega[i].copy(), omega_dot=self.omega_dot[i].copy(),
                               q=self.q[i].copy(), q_dot=self.q_dot[i].copy(),
                               q_ddot=self.q_ddot[i].copy(), tau_ff=self.tau_ff[i].copy(),
                               residual=self.residual[i].copy(), segment=int(self.segment[i]))

    def states(self) -> FloatArray:
        """Return the reference states, shape (n, 13) (layout in ``core/model.py``)."""
        return np.concatenate([self.position, self.quaternion, self.omega, self.q, self.q_dot],
                              axis=1)


class ReferenceSource(Protocol):
    """What a controller needs from a reference (Trajectory, SampledTrajectory)."""

    @property
    def duration(self) -> float:
        """Duration [s]; the reference holds rest after it."""

    @property
    def segment_boundaries(self) -> FloatArray:
        """Start times of the segments and the end time, shape (K + 1,) [s]."""

    def sample(self, t: float) -> ReferenceSample:
        """Return the reference at time ``t`` [s]."""

    def sample_many(self, ts: ArrayLike) -> ReferenceArrays:
        """Return the references at times ``ts`` [s]."""


def sample_times(duration: float, rate_hz: float) -> NDArray[np.float64]:
    """
    Return sample times ``0, 1/rate, ...`` up to and including ``duration`` [s].

    Parameters
    ----------
    duration : float
        Trajectory duration [s], >= 0.
    rate_hz : float
        Sampling rate [Hz], > 0.

    Returns
    -------
    ndarray, shape (K,)
        Increasing times; the last one is exactly ``duration`` (the rest at the end).

    Raises
    ------
    InvalidInputError
        Negative or non-finite duration, non-positive rate.

    """
    if not (np.isfinite(duration) and duration >= 0.0):
        raise InvalidInputError(f'duration must be finite and >= 0, got {duration!r}')
    if not (np.isfinite(rate_hz) and rate_hz > 0.0):
        raise InvalidInputError(f'rate_hz must be positive, got {rate_hz!r}')
    n = int(np.floor(duration * rate_hz + 1e-9))
    ts = np.arange(n + 1) / rate_hz
    if duration - ts[-1] > 1e-9:
        ts = np.append(ts, duration)
    else:
        ts[-1] = duration  # within rounding of the grid: the end itself
    return ts


#: Field names of :class:`ReferenceArrays` (and :class:`ReferenceSample`), in order.
ARRAY_FIELDS = ('t', 'position', 'quaternion', 'omega', 'omega_dot', 'q', 'q_dot', 'q_ddot',
                'tau_ff', 'residual', 'segment')


def merge_arrays(n: int,
                 parts: list[tuple[NDArray[np.int64], ReferenceArrays]]) -> ReferenceArrays:
    """
    Assemble ``n`` samples from parts evaluated separately (a rest, the swings in progress).

    Parameters
    ----------
    n : int
        Number of samples of the result.
    parts : list of (ndarray of int, ReferenceArrays)
        Indices into the result, and the samples that go there (at least one part; together
        they cover every index once).

    Returns
    -------
    ReferenceArrays
        The samples in index order (the only part itself when it covers ``0 .. n - 1``).

    """
    if len(parts) == 1 and parts[0][0].size == n and np.all(parts[0][0] == np.arange(n)):
        return parts[0][1]
    out = {}
    first = parts[0][1]
    for name in ARRAY_FIELDS:
        ref = getattr(first, name)
        out[name] = np.empty((n,) + ref.shape[1:], dtype=ref.dtype)
    for sel, arr in parts:
        for name in ARRAY_FIELDS:
            out[name][sel] = getattr(arr, name)
    return ReferenceArrays(**out)
