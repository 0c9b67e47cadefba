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

"""core.goals: ids, unique stamps, final terminal states, the goal_events line format."""

import pytest

from ros_sphere_robot.core.errors import InvalidInputError
from ros_sphere_robot.core.goals import (DuplicateDeliveries, format_event, GoalBook,
                                         GoalEvent, parse_event, STATUS_NAMES)


def test_stamps_name_one_goal_even_when_the_clock_stands_still():
    book = GoalBook()
    a, b, c = book.add(100), book.add(100), book.add(50)
    assert a.stamp_ns < b.stamp_ns < c.stamp_ns, 'the stamp is the key of a contact path'
    assert len({a.goal_id, b.goal_id, c.goal_id}) == 3 and len(a.goal_id) == 16


def test_ended_goals_never_change_again():
    book = GoalBook()
    g = book.add(1)
    assert book.apply(g.goal_id, GoalEvent.EXECUTING).status == 2
    assert book.apply(g.goal_id, GoalEvent.EXECUTING) is None, 'a repeated event is no change'
    assert book.apply(g.goal_id, GoalEvent.SUCCEEDED, 'plan ended').reason == 'plan ended'
    for late in (GoalEvent.EXECUTING, GoalEvent.ABORTED, GoalEvent.SUPERSEDED):
        assert book.apply(g.goal_id, late) is None, f'{late} after success must not count'
    assert STATUS_NAMES[book.get(g.goal_id).status] == 'succeeded'
    r = book.add(2, GoalEvent.REJECTED, 'path is empty')
    assert r.terminal and STATUS_NAMES[r.status] == 'aborted'


def test_history_keeps_the_newest_goals():
    book = GoalBook(history=3)
    goals = [book.add(k) for k in range(5)]
    assert [r.goal_id for r in book.records()] == [g.goal_id for g in goals[2:]]


def test_event_lines_round_trip_and_bad_lines_are_refused():
    book = GoalBook()
    g = book.add(7)
    line = format_event(g.goal_id, GoalEvent.ABORTED, 'safe stop: x: y')
    assert parse_event(line) == (g.goal_id, GoalEvent.ABORTED, 'safe stop: x: y')
    assert parse_event(format_event(g.goal_id, GoalEvent.SUCCEEDED)) == (
        g.goal_id, GoalEvent.SUCCEEDED, '')
    for bad in ('', 'nonsense', f'{line.split()[0]} exploded', 'not-a-uuid accepted'):
        with pytest.raises(InvalidInputError):
            parse_event(bad)


def test_a_goal_delivered_again_within_the_window_is_acted_on_once():
    repeats = DuplicateDeliveries(window_ns=1_000)
    assert repeats.first(b'goal A', 0), 'the first delivery is acted on'
    assert not repeats.first(b'goal A', 5), "a sender's repeat"
    assert not repeats.first(b'goal A', 1_000), 'a redelivery, still within the window'
    assert repeats.first(b'goal B', 10), 'another message is another goal'
    assert repeats.first(b'goal A', 1_001), 'past the window the same message is a new goal'
    assert len(repeats) == 2, 'what is older than the window is forgotten'


def test_duplicate_window_must_be_positive():
    with pytest.raises(InvalidInputError, match='window_ns'):
        DuplicateDeliveries(0)
