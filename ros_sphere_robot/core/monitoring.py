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
Rate, staleness and latency monitoring of the nodes' loops, without ROS.

Time is an argument: integer nanoseconds of the node's clock (simulated time with
``use_sim_time``), so every class here is tested without rclpy and runs the same on wall and
simulated time.

* :class:`StalenessWatchdog`: whether a stream was fed within its timeout (a controller's
  state, a plant's commands); a clock that jumps backwards counts as stale until fed again.
* :class:`RateMonitor` and :class:`RateStats`: the achieved rate and period jitter of a
  periodic callback over a window of recent periods.
* :class:`DurationWindow`: percentiles of recent durations (latencies, compute times).
* :class:`StatePairing`: when a state-triggered update runs, given the stamps of the two
  state topics (``odom``, ``joint_states``) in whichever order they arrive.
* :class:`TrackingSample` and :func:`tracking_sample`: the lean, pendulum rate and speed of a
  measured state, what the loop supervisor and the drive stop watch on every update.

The nodes report these figures in their diagnostics (``nodes.diagnostics.NodeDiagnostics``).
"""

from __future__ import annotations

from collections import deque
from dataclasses import dataclass
import math
from typing import Any

import numpy as np
from numpy.typing import ArrayLike

from ros_sphere_robot.core.errors import InvalidInputError
from ros_sphere_robot.core.kinematics import quat_matrix_scalar
from ros_sphere_robot.core.model import STATE_SIZE

__all__ = ['StalenessWatchdog', 'RateStats', 'RateMonitor', 'DurationWindow', 'StatePairing',
           'TrackingSample', 'tracking_sample']

_NS = 1_000_000_000


class StalenessWatchdog:
    """
    Tell whether a stream is stale: nothing fed within ``timeout_s`` of the node's clock.

    Time is an argument (integer nanoseconds of the node clock), so the watchdog works with
    simulated time. A clock that jumps backwards (a restarted simulation or bag) makes the last
    feed time meaningless; it counts as stale until fed again.

    Parameters
    ----------
    timeout_s : float
        Maximum age of the last message [s], > 0.

    """

    def __init__(self, timeout_s: float) -> None:
        self.timeout_s = timeout_s
        self._last_ns: int | None = None
        self._was_stale = True
        self.count = 0

    @property
    def timeout_s(self) -> float:
        """Timeout [s]; may be changed at run time."""
        return self._timeout_ns / _NS

    @timeout_s.setter
    def timeout_s(self, value: float) -> None:
        if not (math.isfinite(value) and value > 0.0):
            raise ValueError(f'timeout_s must be positive and finite, got {value!r}')
        self._timeout_ns = int(round(value * _NS))

    def feed(self, now_ns: int) -> None:
        """Record that a message arrived at ``now_ns``."""
        self._last_ns = int(now_ns)
        self.count += 1

    def ever_fed(self) -> bool:
        """Return whether anything was ever fed."""
        return self._last_ns is not None

    def age_s(self, now_ns: int) -> float | None:
        """Return the age of the last message [s], or None if never fed."""
        if self._last_ns is None:
            return None
        return (int(now_ns) - self._last_ns) / _NS

    def is_stale(self, now_ns: int) -> bool:
        """Return whether the stream is stale at ``now_ns``."""
        if self._last_ns is None:
            return True
        age = int(now_ns) - self._last_ns
        return age < 0 or age > self._timeout_ns

    def stale_at(self, t_ns: int) -> bool:
        """
        Return whether the stream was stale at an earlier moment ``t_ns`` (a catch-up).

        Unlike :meth:`is_stale`, a feed later than ``t_ns`` means fresh, not a clock that ran
        backwards: it arrived during the span being caught up.
        """
        if self._last_ns is None:
            return True
        return int(t_ns) - self._last_ns > self._timeout_ns

    def check(self, now_ns: int) -> tuple[bool, bool]:
        """
        Return ``(stale, changed)``: the state at ``now_ns`` and whether it just flipped.

        ``changed`` lets a node log once per transition instead of once per tick.
        """
        stale = self.is_stale(now_ns)
        changed = stale != self._was_stale
        self._was_stale = stale
        return stale, changed


@dataclass(frozen=True)
class RateStats:
    """
    Achieved rate and period jitter of a periodic activity over a window.

    Attributes
    ----------
    count : int
        Number of periods measured.
    rate_hz : float
        Achieved mean rate [Hz] (nan when fewer than 2 ticks).
    period_error_p50_s, period_error_p99_s, period_error_max_s : float
        Percentiles of ``|period - nominal|`` [s].
    max_gap_periods : float
        Longest period divided by the nominal one [-].

    """

    count: int
    rate_hz: float
    period_error_p50_s: float
    period_error_p99_s: float
    period_error_max_s: float
    max_gap_periods: float

    def as_values(self, prefix: str = '') -> dict[str, Any]:
        """Return the figures as diagnostic key/values (milliseconds for errors)."""
        return {f'{prefix}rate_hz': self.rate_hz,
                f'{prefix}period_error_p50_ms': self.period_error_p50_s * 1e3,
                f'{prefix}period_error_p99_ms': self.period_error_p99_s * 1e3,
                f'{prefix}period_error_max_ms': self.period_error_max_s * 1e3,
                f'{prefix}max_gap_periods': self.max_gap_periods}


class RateMonitor:
    """
    Measure the achieved rate and period jitter of a periodic callback.

    Parameters
    ----------
    nominal_rate_hz : float
        The configured rate [Hz], > 0.
    window : int
        Number of most recent periods kept (default 2000: 10 s at 200 Hz).

    """

    def __init__(self, nominal_rate_hz: float, window: int = 2000) -> None:
        if not (math.isfinite(nominal_rate_hz) and nominal_rate_hz > 0.0):
            raise ValueError(f'nominal_rate_hz must be positive, got {nominal_rate_hz!r}')
        self.nominal_period_s = 1.0 / nominal_rate_hz
        self._periods: deque[int] = deque(maxlen=int(window))
        self._last_ns: int | None = None

    def reset(self) -> None:
        """Forget every period measured so far."""
        self._periods.clear()
        self._last_ns = None

    def tick(self, now_ns: int) -> None:
        """Record one occurrence at ``now_ns`` [ns]; a backwards clock restarts the window."""
        now_ns = int(now_ns)
        if self._last_ns is not None:
            if now_ns < self._last_ns:
                self._periods.clear()
            else:
                self._periods.append(now_ns - self._last_ns)
        self._last_ns = now_ns

    def stats(self) -> RateStats:
        """Return the figures over the current window."""
        if not self._periods:
            nan = float('nan')
            return RateStats(0, nan, nan, nan, nan, nan)
        p = np.asarray(self._periods, dtype=float) / _NS
        err = np.abs(p - self.nominal_period_s)
        mean = float(p.mean())
        return RateStats(count=int(p.size), rate_hz=1.0 / mean if mean > 0.0 else float('inf'),
                         period_error_p50_s=float(np.percentile(err, 50)),
                         period_error_p99_s=float(np.percentile(err, 99)),
                         period_error_max_s=float(err.max()),
                         max_gap_periods=float(p.max() / self.nominal_period_s))


class DurationWindow:
    """
    Percentiles of the most recent durations (latencies, compute times) for diagnostics.

    Parameters
    ----------
    size : int
        Number of most recent samples kept (default 2000: 10 s at 200 Hz).

    """

    def __init__(self, size: int = 2000) -> None:
        self._values = np.full(int(size), np.nan)
        self._count = 0

    def add(self, seconds: float) -> None:
        """Record one duration [s]."""
        self._values[self._count % self._values.size] = seconds
        self._count += 1

    def values(self, key: str) -> dict[str, float]:
        """Return ``{key}_p50_ms``, ``{key}_p99_ms``, ``{key}_max_ms`` (nan when empty)."""
        v = self._values[:min(self._count, self._values.size)]
        if v.size == 0:
            nan = float('nan')
            return {f'{key}_p50_ms': nan, f'{key}_p99_ms': nan, f'{key}_max_ms': nan}
        return {f'{key}_p50_ms': float(np.percentile(v, 50)) * 1e3,
                f'{key}_p99_ms': float(np.percentile(v, 99)) * 1e3,
                f'{key}_max_ms': float(v.max()) * 1e3}


class StatePairing:
    """
    When a state-triggered update runs: once per joint_states, with an odom at least as new.

    The robot's state comes on two topics (``odom``, ``joint_states``) that may arrive in
    either order; an update on odometry one step older than the joints would make the closed
    loop depend on delivery timing. ``joints`` / ``odom`` take each arrival's stamp [ns] and
    return whether to update now: at the joints when an odom of the same stamp (or newer by at
    most ``max_lead_ns``: a source that stamps the two differently) is already in, else at the
    first such odom. An odom further ahead is of another timeline (a rebooted plant's clock
    starts again at 0, and its first joint_states can come before its first odom): it never
    completes a state. A backlog of joints is answered once, for the newest.
    """

    def __init__(self, max_lead_ns: int = 100_000_000) -> None:
        self._odom_ns: int | None = None
        self._joints_ns: int | None = None
        self._waiting = False
        self._max_lead_ns = max_lead_ns

    def _pairs(self, odom_ns: int | None, joints_ns: int) -> bool:
        return odom_ns is not None and joints_ns <= odom_ns <= joints_ns + self._max_lead_ns

    @property
    def waiting(self) -> bool:
        """Whether a joint_states waits for its odom."""
        return self._waiting

    def joints(self, stamp_ns: int) -> bool:
        """Record a joint_states stamp; return whether the update runs now."""
        self._joints_ns = stamp_ns
        self._waiting = not self._pairs(self._odom_ns, stamp_ns)
        return not self._waiting

    def odom(self, stamp_ns: int) -> bool:
        """Record an odom stamp; return whether it completes a waiting joint_states."""
        self._odom_ns = stamp_ns
        if self._waiting and self._joints_ns is not None \
                and self._pairs(stamp_ns, self._joints_ns):
            self._waiting = False
            return True
        return False


@dataclass(frozen=True)
class TrackingSample:
    """
    Tracking figures of one control update (from the state and the controller diagnostics).

    Attributes
    ----------
    position_error_m : float
        |p - p_ref| [m] (``ControllerDiagnostics.position_error_norm``).
    lean_rad : float
        Pendulum angle from the floor's downward vertical [rad].
    pendulum_rate_rad_s : float
        Angular rate of the pendulum body axis in the floor frame, |d e_p / dt| [rad/s].
    saturated : bool
        Whether the torque was clipped (``ControllerDiagnostics.saturated``).
    speed_mps : float
        Shell centre speed R |omega_xy| [m/s].
    x_m, y_m : float
        Measured position of the shell centre [m] (NaN: unknown, no jump check).

    """

    position_error_m: float = 0.0
    lean_rad: float = 0.0
    pendulum_rate_rad_s: float = 0.0
    saturated: bool = False
    speed_mps: float = 0.0
    x_m: float = math.nan
    y_m: float = math.nan


def tracking_sample(state: ArrayLike, position_error_m: float, saturated: bool,
                    radius: float) -> TrackingSample:
    """
    Return the :class:`TrackingSample` of a measured state (node-side helper, scalar math).

    Parameters
    ----------
    state : array_like, shape (13,)
        Measured state (layout in ``core/model.py``).
    position_error_m : float
        |p - p_ref| [m] (``ControllerDiagnostics.position_error_norm``).
    saturated : bool
        ``ControllerDiagnostics.saturated``.
    radius : float
        Shell radius R [m].

    Returns
    -------
    TrackingSample
        Lean from the vertical, the pendulum axis rate |(omega + E q_dot) x e_p| and the
        centre speed R |omega_xy| of the state.

    """
    x = state if isinstance(state, np.ndarray) else np.asarray(state, dtype=float)
    if x.shape != (STATE_SIZE,):
        raise InvalidInputError(f'state must be a finite array of shape ({STATE_SIZE},)')
    # Scalar arithmetic (it runs on every control update): R of the shell, the pendulum axis
    # e = R d(q) (kinematics.pendulum_axis), the gimbal axes a1 = R e1, a2 = R e2(q1)
    # (kinematics.gimbal_axes) and e_dot = (omega + a1 q1_dot + a2 q2_dot) x e.
    qx, qy, qz, qw, wx, wy, wz, q1, q2, r1, r2 = (float(v) for v in x[2:13])
    if not all(math.isfinite(v) for v in (qx, qy, qz, qw, wx, wy, wz, q1, q2, r1, r2)):
        raise InvalidInputError(f'state must be a finite array of shape ({STATE_SIZE},)')
    n = qx * qx + qy * qy + qz * qz + qw * qw
    if n < 1e-12:
        raise InvalidInputError('state quaternion must be non-zero')
    r00, r01, r02, r10, r11, r12, r20, r21, r22 = quat_matrix_scalar(qx, qy, qz, qw)
    s1, c1, s2, c2 = math.sin(q1), math.cos(q1), math.sin(q2), math.cos(q2)
    d0, d1, d2 = -s1 * c2, s2, -c1 * c2
    ex, ey, ez = (r00 * d0 + r01 * d1 + r02 * d2, r10 * d0 + r11 * d1 + r12 * d2,
                  r20 * d0 + r21 * d1 + r22 * d2)
    # a2 = R (cos q1, 0, -sin q1)
    a2x, a2y, a2z = r00 * c1 - r02 * s1, r10 * c1 - r12 * s1, r20 * c1 - r22 * s1
    ox, oy, oz = wx + r01 * r1 + a2x * r2, wy + r11 * r1 + a2y * r2, wz + r21 * r1 + a2z * r2
    edx, edy, edz = oy * ez - oz * ey, oz * ex - ox * ez, ox * ey - oy * ex
    return TrackingSample(position_error_m=float(position_error_m),
                          lean_rad=math.acos(max(-1.0, min(1.0, -ez))),
                          pendulum_rate_rad_s=math.sqrt(edx * edx + edy * edy + edz * edz),
                          saturated=bool(saturated),
                          speed_mps=float(radius * math.hypot(wx, wy)),
                          x_m=float(x[0]), y_m=float(x[1]))
