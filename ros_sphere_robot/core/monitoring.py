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

The nodes report these figures in their diagnostics (``nodes.diagnostics.NodeDiagnostics``).
"""

from __future__ import annotations

from collections import deque
from dataclasses import dataclass
import math
from typing import Any

import numpy as np

__all__ = ['StalenessWatchdog', 'RateStats', 'RateMonitor', 'DurationWindow', 'StatePairing']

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
