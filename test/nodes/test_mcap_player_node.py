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
mcap_player: player -> recorder round trip, rate, offset, filter, remap, /clock, loop.

A bag is written with the core writer (a 200 Hz odom stream, a latched contact path, a goal
path); the player node plays it in-process while a recorder node (or a probe) in the same
isolated context listens, spun by an executor in a background thread.
"""

import os
import shutil
import sys
import threading
import time

from geometry_msgs.msg import PoseStamped
from nav_msgs.msg import Odometry, Path as PathMsg
import pytest
from rclpy.executors import SingleThreadedExecutor
from rclpy.node import Node
from rclpy.parameter import Parameter
from rclpy.qos import QoSProfile, ReliabilityPolicy
from rclpy.serialization import deserialize_message, serialize_message

from ros_sphere_robot import bag as rec
from ros_sphere_robot.nodes.mcap_player_node import McapPlayerNode
from ros_sphere_robot.nodes.mcap_recorder_node import McapRecorderNode

from rosgraph_msgs.msg import Clock

pytestmark = pytest.mark.ros
NS = f'/play{os.getpid()}'
T0 = 1_800_000_000_000_000_000
LATCHED = rec.QosProfile(depth=1, durability='transient_local')
STREAM = rec.QosProfile(depth=20)


def _write_bag(bag_dir, src, n=200):
    """Odom at 200 Hz for n samples, a latched contact path at the start, a goal path."""
    with rec.BagWriter(bag_dir) as w:
        c_path = w.add_topic(f'{src}/contact_path', 'nav_msgs/msg/Path', [LATCHED])
        c_goal = w.add_topic(f'{src}/goal_path', 'nav_msgs/msg/Path', [STREAM])
        c_odom = w.add_topic(f'{src}/odom', 'nav_msgs/msg/Odometry', [STREAM])
        path = PathMsg()
        path.header.frame_id = 'odom'
        path.poses = [PoseStamped() for _ in range(3)]
        w.write(c_path, serialize_message(path), T0)
        w.write(c_goal, serialize_message(path), T0 + 2_000_000)
        for i in range(n):
            m = Odometry()
            m.header.stamp.sec, m.header.stamp.nanosec = divmod(i * 5_000_000, 10**9)
            m.pose.pose.position.x = 0.001 * i
            w.write(c_odom, serialize_message(m), T0 + 5_000_000 + i * 5_000_000)
    return rec.read_bag_info(bag_dir)


class _Spinner:
    """Spin some nodes in a background thread."""

    def __init__(self, context, *nodes):
        self.executor = SingleThreadedExecutor(context=context)
        for n in nodes:
            self.executor.add_node(n)
        self._stop = False
        self.thread = threading.Thread(target=self._run, daemon=True)
        self.thread.start()

    def _run(self):
        while not self._stop:
            self.executor.spin_once(timeout_sec=0.01)

    def stop(self):
        self._stop = True
        self.thread.join(timeout=10)
        self.executor.shutdown()


def _wait(condition, timeout_s):
    end = time.monotonic() + timeout_s
    while time.monotonic() < end and not condition():
        time.sleep(0.01)
    return condition()


def _matched(node, topics):
    """Whether each of ``node``'s publishers of ``topics`` has matched a subscription."""
    pubs = [p for p in node.publishers if p.topic_name in topics]
    return len(pubs) == len(topics) and all(p.get_subscription_count() > 0 for p in pubs)


def test_player_to_recorder_round_trip_is_equal(ros_context, tmp_path):
    src = NS + 'a'
    original = _write_bag(tmp_path / 'original', src)
    player = McapPlayerNode(str(tmp_path / 'original'), rate=2.0, context=ros_context)
    recorder = McapRecorderNode([Parameter('bag_name', value=str(tmp_path / 'copy')),
                                 Parameter('discovery_period_s', value=0.1)],
                                namespace=src, context=ros_context)
    spinner = _Spinner(ros_context, recorder)
    try:
        topics = {t.name for t in original.topics}
        assert _wait(lambda: topics <= set(recorder.recorded_topics), 15.0), (
            f'recorder found {recorder.recorded_topics}')
        # Every player writer matched with the recorder's reader (not a sleep).
        assert _wait(lambda: _matched(player, topics), 30.0), 'the recorder did not match'
        before_ns = time.time_ns()  # the source times the recorder stores are this clock
        assert player.play(ros_context.ok) == original.message_count
        assert _wait(lambda: recorder.writer.message_count >= original.message_count, 60.0)
    finally:
        spinner.stop()
        recorder.finish()
        recorder.destroy_node()
        player.destroy_node()
    copy = rec.read_bag_info(tmp_path / 'copy')
    assert {(t.name, t.type, t.message_count) for t in copy.topics} == {
        (t.name, t.type, t.message_count) for t in original.topics}, 'same topics and counts'
    assert copy.topic(f'{src}/contact_path').offered_qos_profiles[0].latched, (
        'the player must offer a latched topic as latched')
    for topic in topics:
        a = list(rec.iter_messages(tmp_path / 'original', [topic]))
        b = list(rec.iter_messages(tmp_path / 'copy', [topic]))
        cls = Odometry if topic.endswith('odom') else PathMsg
        assert [deserialize_message(m.data, cls) for m in a] == [
            deserialize_message(m.data, cls) for m in b], f'{topic}: messages equal, in order'
    a = list(rec.iter_messages(tmp_path / 'original', [f'{src}/odom']))
    b = list(rec.iter_messages(tmp_path / 'copy', [f'{src}/odom']))
    # The player never publishes a message before its due time, its start plus the message's
    # offset in the bag divided by the rate: at rate 2 the last odom message is published at
    # least half its offset after play() began, whatever the load (the recorder stores each
    # message's source time). How close to half the stream's span stays is a figure (printed).
    due_ns = (a[-1].log_time_ns - original.starting_time_ns) / 2.0
    ratio = ((b[-1].publish_time_ns - b[0].publish_time_ns)
             / (a[-1].log_time_ns - a[0].log_time_ns))
    print(f'played span / recorded span at rate 2: {ratio:.3f}', file=sys.stderr)
    assert b[-1].publish_time_ns - before_ns >= due_ns - 1_000_000, (
        'played at rate 2, the last message may not come before half its time in the bag: '
        f'{(b[-1].publish_time_ns - before_ns) * 1e-9:.3f} s after the start, due at '
        f'{due_ns * 1e-9:.3f} s')


def test_filter_remap_offset_and_clock(ros_context, tmp_path):
    src, dst = NS + 'b', NS + 'c'
    info = _write_bag(tmp_path / 'bag', src)
    file = info.files[0]  # a bare .mcap file works as well as the directory
    probe = Node('probe', context=ros_context)
    got = {'odom': [], 'clock': [], 'path': []}
    qos = QoSProfile(depth=500)
    probe.create_subscription(Odometry, f'{dst}/odom', got['odom'].append, qos)
    probe.create_subscription(PathMsg, f'{dst}/contact_path', got['path'].append, qos)
    probe.create_subscription(Odometry, f'{src}/odom', got['path'].append, qos)
    probe.create_subscription(Clock, '/clock', got['clock'].append,
                              QoSProfile(depth=500, reliability=ReliabilityPolicy.RELIABLE))
    player = McapPlayerNode(str(file), rate=4.0, start_offset_s=0.5, topics=[f'{src}/odom'],
                            remaps={src: dst}, clock_hz=100.0, context=ros_context)
    spinner = _Spinner(ros_context, probe)
    try:
        assert _wait(lambda: player.count_subscribers(f'{dst}/odom') > 0
                     and player.count_subscribers('/clock') > 0, 15.0)
        # The probe's readers matched with the player's writers (not a sleep).
        assert _wait(lambda: _matched(player, {f'{dst}/odom', '/clock'}), 30.0)
        published = player.play(ros_context.ok)
        _wait(lambda: len(got['odom']) >= published and len(got['clock']) >= 51, 60.0)
    finally:
        spinner.stop()
        player.destroy_node()
        probe.destroy_node()
    start_ns = T0 + 500_000_000
    expected = [m for m in rec.iter_messages(file, [f'{src}/odom']) if m.log_time_ns >= start_ns]
    assert published == len(expected) == 101, 'samples 99..199 are at or after 0.5 s'
    assert [o.pose.pose.position.x for o in got['odom']] == pytest.approx(
        [0.001 * i for i in range(99, 200)]), 'the played samples, in order'
    assert got['path'] == [], 'filtered-out topics are not played; remapped names only'
    clocks = [c.clock.sec * 10**9 + c.clock.nanosec for c in got['clock']]
    assert len(clocks) == 51, f'100 Hz in bag time over 0.5 s of bag: {len(clocks)} ticks'
    assert clocks == sorted(clocks) and clocks[0] == start_ns, 'clock runs in bag time'
    assert clocks[-1] <= info.end_time_ns


def test_loop_plays_again(ros_context, tmp_path):
    info = _write_bag(tmp_path / 'short', NS + 'd', n=20)
    player = McapPlayerNode(str(tmp_path / 'short'), rate=5.0, loop=True, context=ros_context)
    try:
        n = player.play(lambda: player.published < 3 * info.message_count)
    finally:
        player.destroy_node()
    assert n >= 3 * info.message_count, 'a looping player starts again at the end'


def test_remap_rules():
    remaps = {'/robot1': '/robot2', '/robot1/goal_path': '/other/goal', '/a/b/': '/c'}
    assert rec.remap_topic('/robot1/goal_path', remaps) == '/other/goal'
    assert rec.remap_topic('/robot1/odom', remaps) == '/robot2/odom'
    assert rec.remap_topic('/robot10/odom', remaps) == '/robot10/odom', 'whole segments only'
    assert rec.remap_topic('/a/b/x', remaps) == '/c/x'
    assert rec.topic_selected('/robot1/odom', ['*'], [], '/robot1')
    assert not rec.topic_selected('/robot2/odom', ['*'], [], '/robot1')
    assert rec.topic_selected('/clock', ['*', '/clock'], [], '/robot1')
    assert not rec.topic_selected('/robot1/odom', ['*'], ['odom'], '/robot1')


def test_a_killed_recording_is_recovered_and_played(ros_context, tmp_path):
    from rosbags.rosbag2 import Reader
    w = rec.BagWriter(tmp_path / 'live' / 'run', rec.BagWriterOptions(compression='none'))
    cid = w.add_topic(f'{NS}e/odom', 'nav_msgs/msg/Odometry', [STREAM])
    for i in range(120):
        if i == 100:
            w.flush()  # the last flush before the kill: 100 messages reach the file
        w.write(cid, serialize_message(Odometry()), T0 + i * 5_000_000)
    killed = tmp_path / 'killed' / 'run'
    shutil.copytree(w.path, killed)  # what the OS holds when the recorder is SIGKILLed
    w.close()
    player = McapPlayerNode(str(killed), rate=20.0, context=ros_context)
    try:
        assert player.recovered and player.info.complete
        assert player.info.message_count == 100
        assert player.play(ros_context.ok) == 100, 'every flushed message is played'
    finally:
        player.destroy_node()
    with Reader(killed) as reader:
        assert reader.message_count == 100, 'the player left a finished bag that rosbags opens'
