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
The goal lifecycle topics shared by path_input and trajectory_generator (docs/operation.md).

``goal_status`` (action_msgs/GoalStatusArray, ``GOAL_STATUS_QOS``: latched, depth 1) has one
writer, path_input: the state of the recent goals, newest last, so a late joiner (or a
restarted node) reads the current state in one message. ``goal_events`` (std_msgs/String,
``GOAL_EVENTS_QOS``: latched, depth 20 per writer) carries each transition with its reason,
``'<uuid> <event>[: <reason>]'`` (``core.goals.format_event``), from the node that knows it;
path_input folds the others' events into ``goal_status``.

The goals themselves (``goal_path``, ``goal_pose``) are subscribed with ``GOAL_QOS`` (reliable,
volatile, depth 10: every reliable publisher matches it, volatile or latched);
``RECEIVED_GOALS_QOS`` (latched, depth 10) is that of path_input's record of the goals it acted
on (``received_goal_path``, ``received_goal_pose``), so that a recorder that discovers it late
still gets them.
"""

from __future__ import annotations

from rclpy.qos import DurabilityPolicy, HistoryPolicy, QoSProfile, ReliabilityPolicy

__all__ = ['GOAL_STATUS_QOS', 'GOAL_EVENTS_QOS', 'GOAL_HISTORY', 'GOAL_QOS', 'RECEIVED_GOALS_QOS']

#: Goals listed on goal_status (ended ones stay a while, as an action server's do).
GOAL_HISTORY = 20


def _reliable(depth: int, durability: DurabilityPolicy) -> QoSProfile:
    return QoSProfile(history=HistoryPolicy.KEEP_LAST, depth=depth,
                      reliability=ReliabilityPolicy.RELIABLE, durability=durability)


GOAL_STATUS_QOS = _reliable(1, DurabilityPolicy.TRANSIENT_LOCAL)
GOAL_EVENTS_QOS = _reliable(20, DurabilityPolicy.TRANSIENT_LOCAL)
GOAL_QOS = _reliable(10, DurabilityPolicy.VOLATILE)
RECEIVED_GOALS_QOS = _reliable(10, DurabilityPolicy.TRANSIENT_LOCAL)
