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
The goal lifecycle shared by path_input and trajectory_generator (docs/operation.md).

``goal_status`` (action_msgs/GoalStatusArray, latched, depth 1) has one writer, path_input:
the state of the last :data:`GOAL_HISTORY` goals, newest last, so a late joiner (or a
restarted node) reads the current state in one message. ``goal_events`` (std_msgs/String,
latched, depth 20 per writer) carries each transition with its reason,
``'<uuid> <event>[: <reason>]'`` (``core.goals.format_event``), from the node that knows it;
path_input folds the others' events into ``goal_status``.

The QoS profiles of these topics and of the goals themselves are in ``adapters.qos``
(``GOAL_STATUS_QOS``, ``GOAL_EVENTS_QOS``, ``GOAL_QOS``, ``RECEIVED_GOALS_QOS``).
"""

from __future__ import annotations

__all__ = ['GOAL_HISTORY']

#: Goals listed on goal_status (ended ones stay a while, as an action server's do).
GOAL_HISTORY = 20
