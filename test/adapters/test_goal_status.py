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

"""adapters/goal_status.py: goal records <-> action_msgs/GoalStatusArray."""

from action_msgs.msg import GoalStatus
from rclpy.serialization import deserialize_message, serialize_message
from ros_sphere_robot.adapters.goal_status import (records_to_status_array,
                                                   status_array_to_records)
from ros_sphere_robot.core.goals import GoalRecord


def test_records_survive_the_message_in_order_and_on_the_wire():
    records = [GoalRecord(bytes(range(16)), 1_000_000_001, GoalStatus.STATUS_SUCCEEDED,
                          'the plan ran to its end'),
               GoalRecord(bytes(range(16, 32)), 2_500_000_000, GoalStatus.STATUS_EXECUTING),
               GoalRecord(bytes([255] * 16), 3_000_000_000, GoalStatus.STATUS_ABORTED)]
    msg = records_to_status_array(records)
    assert [s.status for s in msg.status_list] == [r.status for r in records]
    wire = deserialize_message(serialize_message(msg), type(msg))
    back = status_array_to_records(wire)
    assert [(r.goal_id, r.stamp_ns, r.status) for r in back] == \
        [(r.goal_id, r.stamp_ns, r.status) for r in records]
    assert all(r.reason == '' for r in back), 'reasons travel on goal_events, not here'


def test_an_empty_history_is_an_empty_array():
    assert status_array_to_records(records_to_status_array([])) == []
