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

"""adapters/recording.py: rclpy QoS <-> the bag's QosProfile, and the recorder's choices."""

import pytest
from rclpy.qos import DurabilityPolicy, QoSProfile, ReliabilityPolicy
from ros_sphere_robot.adapters import qos
from ros_sphere_robot.adapters.recording import (clock_bytes, message_class, offer_qos,
                                                 qos_from_rclpy, qos_to_rclpy, request_qos)
from ros_sphere_robot.core.errors import InvalidInputError

PROFILES = {name: getattr(qos, name) for name in qos.__all__}


@pytest.mark.parametrize('name', sorted(PROFILES))
def test_every_stack_profile_survives_the_round_trip_through_the_bag_profile(name):
    profile = PROFILES[name]
    back = qos_to_rclpy(qos_from_rclpy(profile))
    for policy in ('history', 'depth', 'reliability', 'durability', 'liveliness'):
        assert getattr(back, policy) == getattr(profile, policy), (name, policy)


def test_the_recorder_subscribes_so_that_every_publisher_matches():
    reliable_latched = qos_from_rclpy(qos.LATCHED_QOS)
    reliable_volatile = qos_from_rclpy(qos.STATE_QOS)
    best_effort = qos_from_rclpy(QoSProfile(depth=5,
                                            reliability=ReliabilityPolicy.BEST_EFFORT))
    sub = request_qos([reliable_latched, reliable_latched])
    assert sub.reliability == ReliabilityPolicy.RELIABLE
    assert sub.durability == DurabilityPolicy.TRANSIENT_LOCAL, 'latched messages recorded'
    sub = request_qos([reliable_latched, reliable_volatile])
    assert sub.durability == DurabilityPolicy.VOLATILE, 'a volatile publisher must match too'
    sub = request_qos([reliable_volatile, best_effort])
    assert sub.reliability == ReliabilityPolicy.BEST_EFFORT, 'a best-effort one too'


def test_the_player_offers_what_was_recorded():
    latched = qos_from_rclpy(qos.LATCHED_QOS)
    offer = offer_qos([latched])
    assert offer.durability == DurabilityPolicy.TRANSIENT_LOCAL
    assert offer.reliability == ReliabilityPolicy.RELIABLE
    assert offer_qos([]).depth == 100


def test_message_classes_and_the_clock():
    from nav_msgs.msg import Odometry
    assert message_class('nav_msgs/msg/Odometry') is Odometry
    with pytest.raises(InvalidInputError, match='pkg/msg/Type'):
        message_class('Odometry')
    from rclpy.serialization import deserialize_message
    from rosgraph_msgs.msg import Clock
    msg = deserialize_message(clock_bytes(12_345_678_901), Clock)
    assert (msg.clock.sec, msg.clock.nanosec) == (12, 345_678_901)
