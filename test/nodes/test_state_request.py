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

"""StateRequest: each request is answered by messages published after it, never older ones."""

import os
import time

from nav_msgs.msg import Odometry
import pytest
from rclpy.executors import SingleThreadedExecutor
from rclpy.node import Node
from ros_sphere_robot.adapters.qos import STATE_QOS
from ros_sphere_robot.nodes.state_request import StateRequest

pytestmark = pytest.mark.ros
NS = f'/state_request_{os.getpid()}'


def _odom(x):
    msg = Odometry()
    msg.pose.pose.position.x = float(x)
    return msg


def test_a_retired_subscriptions_message_never_answers_the_next_request(ros_context):
    node = Node('requester', namespace=NS, context=ros_context)
    probe = Node('probe', namespace=NS, context=ros_context)
    pub = probe.create_publisher(Odometry, 'odom', STATE_QOS)
    answers = []
    request = StateRequest(node, {'odom': Odometry},
                           lambda got: answers.append(got['odom'].pose.pose.position.x))
    executor = SingleThreadedExecutor(context=ros_context)
    executor.add_node(node)
    executor.add_node(probe)

    def spin_until(cond, timeout_s=10.0):
        end = time.monotonic() + timeout_s
        while not cond() and time.monotonic() < end:
            executor.spin_once(timeout_sec=0.01)
        return cond()

    try:
        request.request(node.get_clock().now().nanoseconds)
        assert spin_until(lambda: pub.get_subscription_count() > 0)
        pub.publish(_odom(1.0))
        assert spin_until(lambda: answers == [1.0])
        pub.publish(_odom(2.0))        # reaches only the first request's retired subscription
        request.request(node.get_clock().now().nanoseconds)
        for _ in range(20):
            executor.spin_once(timeout_sec=0.005)
        assert answers == [1.0], 'a message older than the request answered it'

        def answered_after_publishing():   # until the new subscription has matched
            pub.publish(_odom(3.0))
            for _ in range(5):
                executor.spin_once(timeout_sec=0.01)
            return len(answers) == 2
        assert spin_until(answered_after_publishing)
        assert answers == [1.0, 3.0]
    finally:
        executor.shutdown()
        probe.destroy_node()
        node.destroy_node()
