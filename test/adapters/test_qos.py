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

"""adapters.qos: the stack's QoS profiles (reliability, durability, depth) and their matching."""

import pytest
from rclpy.qos import (DurabilityPolicy, HistoryPolicy, qos_check_compatible, QoSCompatibility,
                       QoSProfile, ReliabilityPolicy)

from ros_sphere_robot.adapters import qos

RELIABLE, VOLATILE, LATCHED = (ReliabilityPolicy.RELIABLE, DurabilityPolicy.VOLATILE,
                               DurabilityPolicy.TRANSIENT_LOCAL)

#: name -> (durability, depth); every profile is reliable, keep_last.
PROFILES = {
    'LATCHED_QOS': (LATCHED, 1),
    'STATE_QOS': (VOLATILE, 20),
    'COMMAND_QOS': (VOLATILE, 20),
    'DIAGNOSTICS_QOS': (VOLATILE, 10),
    'MARKERS_QOS': (VOLATILE, 5),
    'MODE_QOS': (LATCHED, 10),
    'CLOCK_QOS': (VOLATILE, 10),
    'GOAL_STATUS_QOS': (LATCHED, 1),
    'GOAL_EVENTS_QOS': (LATCHED, 20),
    'GOAL_QOS': (VOLATILE, 10),
    'INPUT_QOS': (VOLATILE, 10),
    'RECEIVED_GOALS_QOS': (LATCHED, 10),
}


def test_every_exported_profile_is_listed_here():
    assert sorted(qos.__all__) == sorted(PROFILES)


@pytest.mark.parametrize('name', sorted(PROFILES))
def test_profile_policies(name):
    profile = getattr(qos, name)
    durability, depth = PROFILES[name]
    assert isinstance(profile, QoSProfile)
    assert profile.reliability == RELIABLE, name
    assert profile.history == HistoryPolicy.KEEP_LAST, name
    assert profile.durability == durability, name
    assert profile.depth == depth, name


def test_input_qos_is_the_goal_profile():
    assert qos.INPUT_QOS is qos.GOAL_QOS


def _compatible(publisher, subscription):
    return qos_check_compatible(publisher, subscription)[0] != QoSCompatibility.ERROR


def test_a_goal_subscription_matches_volatile_and_latched_publishers():
    """path_input's GOAL_QOS takes goals from RViz, ros2 topic pub (volatile) and latched ones."""
    volatile_default = QoSProfile(depth=10)          # rclpy's and ros2 topic pub's default
    for publisher in (volatile_default, qos.LATCHED_QOS, qos.RECEIVED_GOALS_QOS, qos.INPUT_QOS):
        assert _compatible(publisher, qos.GOAL_QOS)
    # a transient_local subscription would refuse every volatile publisher
    assert not _compatible(volatile_default, qos.LATCHED_QOS)


def test_latched_topics_reach_a_late_latched_subscriber_and_a_best_effort_one_reads_the_clock():
    for profile in (qos.LATCHED_QOS, qos.MODE_QOS, qos.GOAL_STATUS_QOS, qos.GOAL_EVENTS_QOS):
        assert _compatible(profile, profile)
    best_effort = QoSProfile(depth=1, reliability=ReliabilityPolicy.BEST_EFFORT)
    assert _compatible(qos.CLOCK_QOS, best_effort), "rclpy's own /clock subscriber"
