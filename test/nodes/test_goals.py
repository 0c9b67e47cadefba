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
nodes.goals: the goal lifecycle topics shared by path_input and trajectory_generator.

``GOAL_HISTORY`` is the number of goals ``goal_status`` lists (docs/operation.md: "the last
20 goals"): a goal book of that size keeps the newest goals, newest last, ended ones until
newer goals push them out, and one ``GoalStatusArray`` carries them all. The two latched
topics behave as the module says for a late joiner (rclpy, one context per test): it reads
the current ``goal_status`` in one message (depth 1) and the last 20 ``goal_events`` lines of
a writer, in order.
"""

import os
import time

from action_msgs.msg import GoalStatusArray
import pytest
from rclpy.executors import SingleThreadedExecutor
from rclpy.node import Node
from rclpy.qos import DurabilityPolicy, HistoryPolicy, ReliabilityPolicy
from ros_sphere_robot.adapters.goal_status import (records_to_status_array,
                                                   status_array_to_records)
from ros_sphere_robot.adapters.qos import GOAL_EVENTS_QOS, GOAL_STATUS_QOS
from ros_sphere_robot.core.goals import (EVENT_STATUS, format_event, GoalBook, GoalEvent,
                                         parse_event)
from ros_sphere_robot.nodes import goals
from ros_sphere_robot.nodes.goals import GOAL_HISTORY
from std_msgs.msg import String

NS = f'/goals_{os.getpid()}'


def test_goal_status_lists_the_twenty_goals_the_operation_guide_promises():
    assert GOAL_HISTORY == 20 and isinstance(GOAL_HISTORY, int)
    assert len(GoalBook(GOAL_HISTORY)) == 0, 'a valid history for a goal book'


def test_the_module_exports_only_goal_history():
    assert goals.__all__ == ['GOAL_HISTORY']


def test_a_book_of_goal_history_keeps_the_newest_goals_newest_last_in_one_status_array():
    book = GoalBook(GOAL_HISTORY)
    added = [book.add(1_000 * (k + 1)) for k in range(GOAL_HISTORY + 5)]
    kept = book.records()
    assert kept == added[5:], 'the oldest five are forgotten, the order kept'
    msg = records_to_status_array(kept)
    assert len(msg.status_list) == GOAL_HISTORY
    back = status_array_to_records(msg)
    assert [r.goal_id for r in back] == [r.goal_id for r in added[5:]]
    stamps = [r.stamp_ns for r in back]
    assert stamps == sorted(stamps) and stamps[-1] == added[-1].stamp_ns, 'newest last'


def test_an_ended_goal_stays_listed_until_goal_history_newer_goals_push_it_out():
    book = GoalBook(GOAL_HISTORY)
    done = book.add(1)
    book.apply(done.goal_id, GoalEvent.SUCCEEDED, 'the plan ran to its end')
    for k in range(GOAL_HISTORY - 1):
        book.add(2 + k)
    assert book.records()[0].goal_id == done.goal_id, 'still listed, as SUCCEEDED'
    assert book.records()[0].status == EVENT_STATUS[GoalEvent.SUCCEEDED]
    book.add(GOAL_HISTORY + 1)
    assert book.get(done.goal_id) is None and len(book) == GOAL_HISTORY


@pytest.mark.parametrize('qos, depth', [(GOAL_STATUS_QOS, 1), (GOAL_EVENTS_QOS, 20)])
def test_goal_status_and_goal_events_are_reliable_latched_keep_last_topics(qos, depth):
    assert qos.reliability == ReliabilityPolicy.RELIABLE
    assert qos.durability == DurabilityPolicy.TRANSIENT_LOCAL, 'late joiners read them'
    assert qos.history == HistoryPolicy.KEEP_LAST and qos.depth == depth


class _Pair:
    """A writer node and a reader node on one executor, in the test's context."""

    def __init__(self, context, ns):
        self.writer = Node('writer', namespace=ns, context=context)
        self.reader = Node('reader', namespace=ns, context=context)
        self.executor = SingleThreadedExecutor(context=context)
        self.executor.add_node(self.writer)
        self.executor.add_node(self.reader)

    def spin_until(self, cond, timeout_s=30.0):
        end = time.monotonic() + timeout_s
        while not cond() and time.monotonic() < end:
            self.executor.spin_once(timeout_sec=0.01)
        return cond()

    def close(self):
        self.executor.shutdown()
        self.reader.destroy_node()
        self.writer.destroy_node()


@pytest.mark.ros
def test_a_late_joiner_reads_the_current_goal_status_in_one_message(ros_context):
    pair = _Pair(ros_context, NS + '_status')
    try:
        pub = pair.writer.create_publisher(GoalStatusArray, 'goal_status', GOAL_STATUS_QOS)
        book = GoalBook(GOAL_HISTORY)
        published = []
        for k in range(3):                       # three states of the goals, the last current
            goal = book.add(1_000 * (k + 1))
            book.apply(goal.goal_id, GoalEvent.EXECUTING)
            published.append(book.records())
            pub.publish(records_to_status_array(published[-1]))
        got = []
        pair.reader.create_subscription(GoalStatusArray, 'goal_status', got.append,
                                        GOAL_STATUS_QOS)
        assert pair.spin_until(lambda: bool(got)), 'the latched state reaches a late joiner'
        first = status_array_to_records(got[0])
        assert [(r.goal_id, r.stamp_ns, r.status) for r in first] == [
            (r.goal_id, r.stamp_ns, r.status) for r in published[-1]], (
            'the first message a late joiner reads is the current state, not an older one')
        assert len(first) == 3 and first[-1].status == EVENT_STATUS[GoalEvent.EXECUTING]
    finally:
        pair.close()


@pytest.mark.ros
def test_a_late_joiner_gets_a_writers_last_twenty_goal_events_in_order(ros_context):
    pair = _Pair(ros_context, NS + '_events')
    try:
        pub = pair.writer.create_publisher(String, 'goal_events', GOAL_EVENTS_QOS)
        book = GoalBook(GOAL_HISTORY)
        lines = []
        for k in range(25):
            goal = book.add(k + 1)
            lines.append(format_event(goal.goal_id, GoalEvent.EXECUTING, f'planned {k}'))
            pub.publish(String(data=lines[-1]))
        got = []
        pair.reader.create_subscription(String, 'goal_events', lambda m: got.append(m.data),
                                        GOAL_EVENTS_QOS)
        assert pair.spin_until(lambda: len(got) >= 20)
        assert got == lines[5:], 'the last 20 lines of the writer, oldest first'
        goal_id, event, reason = parse_event(got[-1])
        assert goal_id == book.records()[-1].goal_id
        assert event is GoalEvent.EXECUTING and reason == 'planned 24'
    finally:
        pair.close()
