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

"""PolledReader: messages queue until taken, in order, with timestamps; owner's remappings."""

import os
import time

import pytest
from rclpy.executors import SingleThreadedExecutor
from rclpy.node import Node
from rclpy.qos import QoSProfile, ReliabilityPolicy
from rclpy.serialization import deserialize_message
from ros_sphere_robot.nodes.polling import PolledReader
from std_msgs.msg import Int32

pytestmark = pytest.mark.ros
QOS = QoSProfile(depth=50, reliability=ReliabilityPolicy.RELIABLE)
NS = f'/poll{os.getpid()}'


def _matched(pub, timeout_s=10.0):
    end = time.monotonic() + timeout_s
    while time.monotonic() < end and pub.get_subscription_count() == 0:
        time.sleep(0.01)
    return pub.get_subscription_count() > 0


def _wait_queued(reader, sub, timeout_s=10.0):
    """Take one message, waiting until it is there (delivery is asynchronous)."""
    end = time.monotonic() + timeout_s
    while time.monotonic() < end:
        got = reader.take(sub)
        if got is not None:
            return got
        time.sleep(0.005)
    return None


def test_messages_queue_until_taken_in_order_with_their_timestamps(ros_context):
    owner = Node('owner', namespace=NS + 'a', context=ros_context)
    reader = PolledReader(owner)
    try:
        sub = reader.subscribe(Int32, 'counts', QOS)
        pub = owner.create_publisher(Int32, 'counts', QOS)
        assert _matched(pub)
        assert reader.take(sub) is None, 'nothing published yet'
        before = time.time_ns()
        for i in range(5):
            pub.publish(Int32(data=i))
        first = _wait_queued(reader, sub)
        assert first is not None
        rest = []
        end = time.monotonic() + 10.0
        while len(rest) < 4 and time.monotonic() < end:
            got = reader.take(sub)
            if got is None:
                time.sleep(0.005)
            else:
                rest.append(got)
        taken = [first] + rest
        assert [deserialize_message(t.data, Int32).data for t in taken] == [0, 1, 2, 3, 4]
        assert all(before <= t.source_ns <= t.received_ns <= time.time_ns() for t in taken)
        assert reader.take(sub) is None, 'every message is taken once'
    finally:
        reader.destroy()
        owner.destroy_node()


def test_take_newest_drains_the_queue(ros_context):
    owner = Node('owner', namespace=NS + 'b', context=ros_context)
    reader = PolledReader(owner)
    try:
        sub = reader.subscribe(Int32, 'counts', QOS)
        pub = owner.create_publisher(Int32, 'counts', QOS)
        assert _matched(pub)
        assert reader.take_newest(sub) is None
        for i in range(10):
            pub.publish(Int32(data=i))
        pub.publish(Int32(data=99))
        sentinel_seen = []
        end = time.monotonic() + 10.0
        while not sentinel_seen and time.monotonic() < end:
            got = reader.take_newest(sub)
            if got is not None and deserialize_message(got.data, Int32).data == 99:
                sentinel_seen.append(got)
            time.sleep(0.005)
        assert sentinel_seen, 'the newest message is the last one published'
        assert reader.take(sub) is None, 'take_newest leaves nothing behind'
    finally:
        reader.destroy()
        owner.destroy_node()


def test_no_executor_dispatches_the_reader_and_its_node_is_hidden(ros_context):
    owner = Node('owner', namespace=NS + 'c', context=ros_context)
    reader = PolledReader(owner)
    executor = SingleThreadedExecutor(context=ros_context)
    executor.add_node(owner)
    try:
        sub = reader.subscribe(Int32, 'counts', QOS)
        pub = owner.create_publisher(Int32, 'counts', QOS)
        assert _matched(pub)
        pub.publish(Int32(data=7))
        end = time.monotonic() + 0.5
        while time.monotonic() < end:
            executor.spin_once(timeout_sec=0.01)   # spinning the owner leaves the queue alone
        got = _wait_queued(reader, sub)
        assert got is not None and deserialize_message(got.data, Int32).data == 7
        assert reader.node.get_name().startswith('_'), 'hidden from ros2 node list'
        assert reader.node.get_namespace() == owner.get_namespace()
    finally:
        executor.shutdown()
        reader.destroy()
        owner.destroy_node()


def test_topic_names_follow_the_owners_remapping(ros_context):
    owner = Node('owner', namespace=NS + 'd', context=ros_context,
                 cli_args=['--ros-args', '-r', 'counts:=renamed'])
    reader = PolledReader(owner)
    try:
        sub = reader.subscribe(Int32, 'counts', QOS)
        assert sub.topic_name == f'{NS}d/renamed'
        pub = owner.create_publisher(Int32, f'{NS}d/renamed', QOS)
        assert _matched(pub)
        pub.publish(Int32(data=3))
        got = _wait_queued(reader, sub)
        assert got is not None and deserialize_message(got.data, Int32).data == 3
    finally:
        reader.destroy()
        owner.destroy_node()
