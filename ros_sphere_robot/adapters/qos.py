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
The QoS profiles of the stack's topics, in one place so that publishers and subscribers match.

Every node, tool and test takes its profiles from here (``tools`` too, without importing a
node module).

========================== ======================================== ==========================
profile                     policy                                   used for
========================== ======================================== ==========================
``LATCHED_QOS``             reliable, transient_local, keep_last 1   plans, contact paths
``STATE_QOS``               reliable, volatile, keep_last 20         odom, joint_states
                            (100 ms at 200 Hz)
``COMMAND_QOS``             reliable, volatile, keep_last 20         effort_cmd
``DIAGNOSTICS_QOS``         reliable, volatile, keep_last 10         diagnostics
``MARKERS_QOS``             reliable, volatile, keep_last 5          markers
``MODE_QOS``                reliable, transient_local, keep_last 10  control_mode (every
                                                                     transition kept)
``CLOCK_QOS``               reliable, volatile, keep_last 10         /clock (matches rclpy's
                                                                     best-effort ``/clock``
                                                                     subscriber as well)
``GOAL_STATUS_QOS``         reliable, transient_local, keep_last 1   goal_status
``GOAL_EVENTS_QOS``         reliable, transient_local, keep_last 20  goal_events
``GOAL_QOS`` (and its       reliable, volatile, keep_last 10         goal_path, goal_pose
alias ``INPUT_QOS``)                                                 (path_input subscribes)
``RECEIVED_GOALS_QOS``      reliable, transient_local, keep_last 10  received_goal_path,
                                                                     received_goal_pose
========================== ======================================== ==========================

The goal lifecycle (docs/operation.md, "Goal lifecycle"): ``goal_status`` has one writer,
path_input, and holds the state of the recent goals, newest last, so a late joiner (or a
restarted node) reads the current state in one message; ``goal_events`` carries each
transition with its reason from the node that knows it (depth 20 per writer). The goals
themselves are subscribed with ``GOAL_QOS``, which every reliable publisher matches, volatile
or latched (RViz's goal tool, Nav2, ``ros2 topic pub``); ``INPUT_QOS`` is the same profile
under the name a goal sender (a test, ``run_stack``) publishes with. ``RECEIVED_GOALS_QOS`` is
that of path_input's record of the goals it acted on, so that a recorder that discovers it
late still gets them.
"""

from __future__ import annotations

from rclpy.qos import DurabilityPolicy, HistoryPolicy, QoSProfile, ReliabilityPolicy

__all__ = ['LATCHED_QOS', 'STATE_QOS', 'COMMAND_QOS', 'DIAGNOSTICS_QOS', 'MARKERS_QOS',
           'MODE_QOS', 'CLOCK_QOS', 'GOAL_STATUS_QOS', 'GOAL_EVENTS_QOS', 'GOAL_QOS',
           'INPUT_QOS', 'RECEIVED_GOALS_QOS']


def _reliable(depth: int, latched: bool = False) -> QoSProfile:
    """Return a reliable keep-last profile of ``depth``, transient_local when ``latched``."""
    return QoSProfile(history=HistoryPolicy.KEEP_LAST, depth=depth,
                      reliability=ReliabilityPolicy.RELIABLE,
                      durability=(DurabilityPolicy.TRANSIENT_LOCAL if latched
                                  else DurabilityPolicy.VOLATILE))


LATCHED_QOS = _reliable(1, latched=True)
STATE_QOS = _reliable(20)
COMMAND_QOS = _reliable(20)
DIAGNOSTICS_QOS = _reliable(10)
MARKERS_QOS = _reliable(5)
MODE_QOS = _reliable(10, latched=True)
CLOCK_QOS = _reliable(10)

GOAL_STATUS_QOS = _reliable(1, latched=True)
GOAL_EVENTS_QOS = _reliable(20, latched=True)
GOAL_QOS = _reliable(10)
#: The volatile goal profile (``GOAL_QOS``), the one every goal publisher matches.
INPUT_QOS = GOAL_QOS
RECEIVED_GOALS_QOS = _reliable(10, latched=True)
