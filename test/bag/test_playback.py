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

"""Tests of :mod:`ros_sphere_robot.bag.playback`: the schedule of messages and clock ticks."""

import pytest
from ros_sphere_robot import bag as rec
from ros_sphere_robot.core.errors import InvalidInputError


def test_playback_schedule_keeps_original_timing_scaled_by_rate():
    msgs = [rec.RawMessage('/t', 'std_msgs/msg/Float64MultiArray', 10_000_000_000 + k * 10**8,
                           0, b'') for k in range(5)]
    events = list(rec.playback_events(msgs, start_ns=10_000_000_000, rate=2.0,
                                      clock_period_ns=50_000_000, time_offset_s=1.0))
    published = [e for e in events if e.message is not None]
    assert [e.due_s for e in published] == pytest.approx([1.0, 1.05, 1.1, 1.15, 1.2]), (
        '0.1 s apart in the bag, played twice as fast, is 0.05 s apart on the wall clock')
    ticks = [e for e in events if e.message is None]
    assert [e.bag_time_ns - 10_000_000_000 for e in ticks] == [k * 50_000_000 for k in range(9)]
    dues = [e.due_s for e in events]
    assert dues == sorted(dues), 'events come in time order'
    with pytest.raises(InvalidInputError):
        list(rec.playback_events(msgs, 0, rate=0.0))


def test_without_a_clock_period_only_the_messages_are_scheduled():
    msgs = [rec.RawMessage('/t', 'std_msgs/msg/Empty', t, 0, b'') for t in (5, 5, 7)]
    events = list(rec.playback_events(msgs, start_ns=5))
    assert [e.message for e in events] == msgs, 'same order, equal times kept'
    assert [e.bag_time_ns for e in events] == [5, 5, 7]
    assert [e.due_s for e in events] == pytest.approx([0.0, 0.0, 2e-9])
    assert list(rec.playback_events([], 0, clock_period_ns=10)) == [], 'no messages: no ticks'
