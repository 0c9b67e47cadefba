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
Goal records (``core.goals``) <-> ``action_msgs/GoalStatusArray``, one function per direction.

``GoalInfo.goal_id`` carries the goal's UUID, ``GoalInfo.stamp`` its acceptance stamp (the
header stamp of its ``contact_path``). The reasons are not in the message (``GoalStatus`` has
no text field): they travel on ``goal_events`` (``core.goals.format_event``).
"""

from __future__ import annotations

from typing import Iterable

from action_msgs.msg import GoalInfo, GoalStatus, GoalStatusArray

from ros_sphere_robot.adapters.paths import ns_to_stamp, stamp_to_ns
from ros_sphere_robot.core.goals import GoalRecord

from unique_identifier_msgs.msg import UUID

__all__ = ['records_to_status_array', 'status_array_to_records']


def records_to_status_array(records: Iterable[GoalRecord]) -> GoalStatusArray:
    """Return the ``GoalStatusArray`` of the goals, in the order given (newest last)."""
    msg = GoalStatusArray()
    for record in records:
        status = GoalStatus()
        status.goal_info = GoalInfo(goal_id=UUID(uuid=list(record.goal_id)),
                                    stamp=ns_to_stamp(record.stamp_ns))
        status.status = int(record.status)
        msg.status_list.append(status)
    return msg


def status_array_to_records(msg: GoalStatusArray) -> list[GoalRecord]:
    """Return the goals of a ``GoalStatusArray`` (reasons empty: see ``goal_events``)."""
    return [GoalRecord(goal_id=bytes(bytearray(s.goal_info.goal_id.uuid)),
                       stamp_ns=stamp_to_ns(s.goal_info.stamp), status=int(s.status))
            for s in msg.status_list]
