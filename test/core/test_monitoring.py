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

"""core.monitoring without ROS: staleness watchdog, rate monitor, duration window, pairing."""

import math

import numpy as np
import pytest

from ros_sphere_robot.core.monitoring import (DurationWindow, RateMonitor, RateStats,
                                              StalenessWatchdog, StatePairing)

MS = 1_000_000


# -- StalenessWatchdog ---------------------------------------------------------------------
def test_watchdog_goes_stale_after_the_timeout_and_on_a_backwards_clock():
    dog = StalenessWatchdog(0.1)
    assert dog.is_stale(0) and not dog.ever_fed(), 'never fed is stale'
    dog.feed(1000 * MS)
    assert dog.check(1050 * MS) == (False, True), 'fresh after a feed (a transition)'
    assert dog.check(1099 * MS) == (False, False)
    assert dog.check(1101 * MS) == (True, True), 'stale once older than the timeout'
    assert dog.is_stale(900 * MS), 'a clock that went backwards cannot vouch for freshness'
    dog.timeout_s = 1.0
    assert not dog.is_stale(1500 * MS)
    with pytest.raises(ValueError):
        dog.timeout_s = 0.0


def test_watchdog_counts_feeds_and_reports_the_age():
    dog = StalenessWatchdog(0.05)
    assert dog.age_s(123) is None and dog.count == 0
    dog.feed(2000 * MS)
    dog.feed(2010 * MS)
    assert dog.count == 2 and dog.ever_fed()
    assert dog.age_s(2035 * MS) == pytest.approx(0.025)
    assert dog.timeout_s == pytest.approx(0.05)


def test_watchdog_stale_at_an_earlier_moment_of_a_catch_up():
    """A feed later than the moment asked about is fresh (it came during the catch-up)."""
    dog = StalenessWatchdog(0.1)
    assert dog.stale_at(0), 'never fed'
    dog.feed(1000 * MS)
    assert not dog.stale_at(950 * MS), 'is_stale would call this a backwards clock'
    assert dog.is_stale(950 * MS)
    assert not dog.stale_at(1100 * MS) and dog.stale_at(1101 * MS)


@pytest.mark.parametrize('bad', [0.0, -1.0, math.inf, math.nan])
def test_watchdog_refuses_a_timeout_that_is_not_positive_and_finite(bad):
    with pytest.raises(ValueError, match='timeout_s must be positive and finite'):
        StalenessWatchdog(bad)


# -- RateMonitor, RateStats ----------------------------------------------------------------
def test_rate_monitor_reports_rate_jitter_and_gaps():
    mon = RateMonitor(200.0)
    rng = np.random.default_rng(3)
    t = 0
    first = None
    for k in range(1000):
        t += 5 * MS + int(rng.uniform(0, 0.2 * MS))  # late by 0..0.2 ms
        if k == 500:
            t += 10 * MS                             # one tick lost: a 3-period gap
        mon.tick(t)
        first = t if first is None else first
    st = mon.stats()
    assert st.count == 999
    assert st.rate_hz == pytest.approx(1e9 * 999 / (t - first), rel=1e-9)
    assert 0.05e-3 < st.period_error_p50_s < 0.15e-3, 'median lateness ~0.1 ms'
    assert st.period_error_max_s == pytest.approx(10e-3, abs=0.3e-3)
    assert st.max_gap_periods == pytest.approx(3.0, abs=0.05)
    mon.tick(0)                                      # clock reset: window restarts
    assert mon.stats().count == 0


def test_rate_monitor_window_reset_and_empty_stats():
    mon = RateMonitor(100.0, window=3)
    empty = mon.stats()
    assert empty.count == 0 and math.isnan(empty.rate_hz) and math.isnan(empty.max_gap_periods)
    for k in range(10):
        mon.tick(k * 10 * MS)
    assert mon.stats().count == 3, 'only the most recent periods are kept'
    assert mon.stats().rate_hz == pytest.approx(100.0)
    assert mon.stats().period_error_max_s == pytest.approx(0.0, abs=1e-12)
    mon.reset()
    mon.tick(5 * MS)
    assert mon.stats().count == 0, 'the first tick after a reset measures no period'


@pytest.mark.parametrize('bad', [0.0, -5.0, math.inf, math.nan])
def test_rate_monitor_refuses_a_nominal_rate_that_is_not_positive(bad):
    with pytest.raises(ValueError, match='nominal_rate_hz must be positive'):
        RateMonitor(bad)


def test_rate_stats_as_diagnostic_values_in_milliseconds():
    st = RateStats(count=10, rate_hz=199.5, period_error_p50_s=1e-4, period_error_p99_s=2e-3,
                   period_error_max_s=3e-3, max_gap_periods=1.5)
    assert st.as_values('tick_') == {
        'tick_rate_hz': 199.5, 'tick_period_error_p50_ms': pytest.approx(0.1),
        'tick_period_error_p99_ms': pytest.approx(2.0),
        'tick_period_error_max_ms': pytest.approx(3.0), 'tick_max_gap_periods': 1.5}
    assert set(st.as_values()) == {'rate_hz', 'period_error_p50_ms', 'period_error_p99_ms',
                                   'period_error_max_ms', 'max_gap_periods'}


# -- DurationWindow ------------------------------------------------------------------------
def test_duration_window_percentiles_in_milliseconds():
    win = DurationWindow()
    empty = win.values('compute')
    assert set(empty) == {'compute_p50_ms', 'compute_p99_ms', 'compute_max_ms'}
    assert all(math.isnan(v) for v in empty.values()), 'nan when nothing was added'
    for k in range(1, 101):
        win.add(k * 1e-3)                            # 1 .. 100 ms
    v = win.values('compute')
    assert v['compute_p50_ms'] == pytest.approx(50.5)
    assert v['compute_p99_ms'] == pytest.approx(99.01)
    assert v['compute_max_ms'] == pytest.approx(100.0)


def test_duration_window_keeps_the_most_recent_samples_only():
    win = DurationWindow(size=4)
    for seconds in (1.0, 1.0, 1.0, 1.0, 0.002, 0.004, 0.003, 0.001):
        win.add(seconds)
    v = win.values('lat')
    assert v['lat_max_ms'] == pytest.approx(4.0), 'the old 1 s samples are overwritten'
    assert v['lat_p50_ms'] == pytest.approx(2.5)


# -- StatePairing --------------------------------------------------------------------------
def test_either_order_gives_one_update_per_state():
    p = StatePairing()
    assert not p.joints(5) and p.odom(5), 'joints first: the update waits for its odom'
    assert not p.odom(10) and p.joints(10), 'odom first: the update runs at the joints'
    assert not p.odom(10), 'a repeated odom is no second update'


def test_a_backlog_of_joints_is_answered_once_with_its_own_odom():
    p = StatePairing()
    p.odom(0)
    p.joints(0)
    assert not p.joints(5) and not p.joints(10), 'two joints before their odoms'
    assert p.waiting
    assert not p.odom(5), 'odom 5 is older than the newest joints (10): no mixed update'
    assert p.odom(10), 'the newest pair'
    assert not p.waiting
    assert not p.odom(15), 'nothing is waiting'


def test_a_source_stamping_odom_later_still_updates_once_per_joints():
    p = StatePairing()
    assert not p.joints(100) and p.odom(101)
    assert not p.joints(200) and p.odom(201)
    assert not p.odom(202)


def test_an_odom_of_another_timeline_never_completes_a_state():
    """A rebooted plant: its clock starts at 0 again, its first joints before its first odom."""
    p = StatePairing(max_lead_ns=100_000_000)
    p.odom(43_000_000_000)
    assert p.joints(43_000_000_000), 'the old timeline pairs as usual'
    assert not p.joints(5_000_000), 'the stale odom 43 s ahead is not the robot now'
    assert p.odom(5_000_000), "the rebooted plant's own odom completes the state"
    assert not p.joints(10_000_000) and p.odom(10_100_000), 'a small lead still pairs'
