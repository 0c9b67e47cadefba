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
mcap_recorder: a stack's worth of topics -> bag -> two independent readers; signals; SIGKILL.

The "live stack" is a publisher node with every topic and message type of the stack (latched
plans published before the recorder starts, 200 Hz streams after it subscribed). The bag is
read back by ``rosbags`` (its own Jazzy type store) and by ``mcap`` + the ``mcap_ros2`` decoder
(the stored schemas), and compared message by message with what was published. The SIGINT,
SIGTERM and SIGKILL tests start the installed executable as a separate process.
"""

import os
from pathlib import Path
import shutil
import signal
import subprocess
import sys
import time

from ament_index_python.packages import get_package_prefix
from diagnostic_msgs.msg import DiagnosticArray, DiagnosticStatus, KeyValue
from geometry_msgs.msg import PoseStamped, Transform, Twist
from mcap.reader import make_reader
from mcap_ros2.decoder import DecoderFactory
from nav_msgs.msg import Odometry, Path as PathMsg
import pytest
from rclpy.executors import SingleThreadedExecutor
from rclpy.parameter import Parameter
from rclpy.qos import DurabilityPolicy, HistoryPolicy, QoSProfile, ReliabilityPolicy
from rclpy.serialization import deserialize_message, serialize_message

from ros_sphere_robot import bag as rec
from ros_sphere_robot.adapters.recording import message_class
from ros_sphere_robot.nodes.mcap_recorder_node import McapRecorderNode

from rosbags.rosbag2 import Reader
from rosbags.typesys import get_typestore, Stores
from rosgraph_msgs.msg import Clock
from sensor_msgs.msg import JointState
from std_msgs.msg import Float64MultiArray
from trajectory_msgs.msg import (JointTrajectory, JointTrajectoryPoint,
                                 MultiDOFJointTrajectory, MultiDOFJointTrajectoryPoint)
from visualization_msgs.msg import Marker, MarkerArray

pytestmark = pytest.mark.ros
STORE = get_typestore(Stores.ROS2_JAZZY)
LATCHED = QoSProfile(history=HistoryPolicy.KEEP_LAST, depth=1,
                     reliability=ReliabilityPolicy.RELIABLE,
                     durability=DurabilityPolicy.TRANSIENT_LOCAL)
# Reliable, and deeper than anything a test sends (at most about 4400 messages a topic): no
# sample is ever dropped from the writer's history, so 'gap-free' is what reliable QoS
# guarantees, not what a quick recorder happens to achieve on a quiet machine.
STREAM = QoSProfile(history=HistoryPolicy.KEEP_LAST, depth=10000,
                    reliability=ReliabilityPolicy.RELIABLE)
#: The recorder's subscription depth in the process tests: deeper than all they send.
QUEUE_DEPTH = 100000
NS = f'/rec{os.getpid()}'


def _stamp(msg, i):
    msg.header.stamp.sec, msg.header.stamp.nanosec = divmod(1_000_000 + i * 5_000_000, 10**9)
    return msg


def _path(n):
    p = PathMsg()
    p.header.frame_id = 'odom'
    for k in range(n):
        ps = PoseStamped()
        ps.header.frame_id = 'odom'
        ps.pose.position.x = 0.5 * k
        ps.pose.orientation.w = 1.0
        p.poses.append(ps)
    return p


def _latched_messages():
    traj = JointTrajectory(joint_names=['pendulum_q1', 'pendulum_q2'])
    for k in range(3):
        traj.points.append(JointTrajectoryPoint(positions=[0.1 * k, 0.0],
                                                velocities=[0.1, 0.0],
                                                accelerations=[0.0, 0.0],
                                                effort=[0.2 * k, 0.0]))
        traj.points[-1].time_from_start.sec = k
    shell = MultiDOFJointTrajectory(joint_names=['shell'])
    for k in range(3):
        pt = MultiDOFJointTrajectoryPoint(transforms=[Transform()], velocities=[Twist()],
                                          accelerations=[Twist()])
        pt.transforms[0].translation.x = 0.3 * k
        pt.time_from_start.sec = k
        shell.points.append(pt)
    return {'contact_path': _path(4), 'planned_trajectory': traj,
            'planned_shell_trajectory': shell, 'planned_path': _path(6)}


def _stream_message(topic, i):
    if topic == 'odom':
        m = _stamp(Odometry(), i)
        m.header.frame_id, m.child_frame_id = 'odom', 'base_link'
        m.pose.pose.position.x = 0.001 * i
        m.pose.pose.orientation.w = 1.0
        return m
    if topic == 'joint_states':
        return _stamp(JointState(name=['pendulum_q1', 'pendulum_q2'],
                                 position=[0.01 * i, -0.01 * i], velocity=[0.0, 1.0],
                                 effort=[0.5, -0.5]), i)
    if topic == 'effort_cmd':
        return Float64MultiArray(data=[0.01 * i, -0.02 * i])
    if topic == 'diagnostics':
        return _stamp(DiagnosticArray(status=[DiagnosticStatus(
            name='probe: test', message='ok', values=[KeyValue(key='i', value=str(i))])]), i)
    if topic == 'markers':
        return MarkerArray(markers=[_stamp(Marker(ns='shell', id=i % 3), i)])
    if topic == 'goal_pose':
        return _stamp(PoseStamped(), i)
    if topic == 'goal_path':
        return _path(2 + i % 3)
    raise KeyError(topic)


STREAMS = {'odom': Odometry, 'joint_states': JointState, 'effort_cmd': Float64MultiArray,
           'diagnostics': DiagnosticArray, 'markers': MarkerArray, 'goal_pose': PoseStamped,
           'goal_path': PathMsg}
LATCHED_TYPES = {'contact_path': PathMsg, 'planned_trajectory': JointTrajectory,
                 'planned_shell_trajectory': MultiDOFJointTrajectory, 'planned_path': PathMsg}


def _spin_until(executor, condition, timeout_s):
    end = time.monotonic() + timeout_s
    while time.monotonic() < end and not condition():
        executor.spin_once(timeout_sec=0.01)
    return condition()


def test_stack_topics_are_recorded_and_read_back_intact_by_two_readers(ros_context, tmp_path):
    from rclpy.node import Node
    ns = NS + 'a'
    probe = Node('stack_probe', namespace=ns, context=ros_context)
    sent = {}
    latched_pubs = []
    for topic, msg in _latched_messages().items():
        pub = probe.create_publisher(LATCHED_TYPES[topic], topic, LATCHED)
        pub.publish(msg)          # before the recorder exists: must still be recorded
        latched_pubs.append(pub)
        sent[f'{ns}/{topic}'] = [msg]
    pubs = {t: probe.create_publisher(cls, t, STREAM) for t, cls in STREAMS.items()}
    clock_pub = probe.create_publisher(Clock, '/clock', STREAM)

    bag = tmp_path / 'live'
    recorder = McapRecorderNode([Parameter('bag_name', value=str(bag)),
                                 Parameter('discovery_period_s', value=0.1)],
                                namespace=ns, context=ros_context)
    executor = SingleThreadedExecutor(context=ros_context)
    executor.add_node(probe)
    executor.add_node(recorder)
    wanted = {f'{ns}/{t}' for t in list(STREAMS) + list(LATCHED_TYPES)} | {'/clock'}
    assert _spin_until(executor, lambda: wanted <= set(recorder.recorded_topics), 60.0), (
        f'the recorder must find every stack topic; has {recorder.recorded_topics}')
    # Every writer matched with the recorder's reader before the first message (a fixed sleep
    # is no guarantee on a loaded machine).
    assert _spin_until(executor, lambda: all(p.get_subscription_count() > 0
                                             for p in [*pubs.values(), clock_pub]), 30.0), \
        'the recorder did not subscribe to every stream'
    n = 200
    for i in range(n):
        for topic, pub in pubs.items():
            if topic in ('goal_path', 'goal_pose') and i % 50:
                continue
            msg = _stream_message(topic, i)
            pub.publish(msg)
            sent.setdefault(f'{ns}/{topic}', []).append(msg)
        clock = Clock()
        clock.clock.nanosec = i * 5_000_000
        clock_pub.publish(clock)
        sent.setdefault('/clock', []).append(clock)
        # Let the recorder catch up every 20 (keeps its queue short; nothing can be lost).
        if i % 20 == 19:
            so_far = sum(len(v) for v in sent.values())
            _spin_until(executor, lambda: recorder.writer.message_count >= so_far, 10.0)
    total = sum(len(v) for v in sent.values())
    assert _spin_until(executor, lambda: recorder.writer.message_count >= total, 20.0), (
        f'{recorder.writer.message_count} of {total} messages arrived')
    recorder.finish()
    executor.shutdown()
    recorder.destroy_node()
    probe.destroy_node()

    # rosbags, deserialising every message with its own Jazzy definitions.
    got = {}
    with Reader(bag) as reader:
        types = {c.topic: c.msgtype for c in reader.connections}
        for conn, _, data in reader.messages():
            STORE.deserialize_cdr(bytes(data), conn.msgtype)  # must decode
            got.setdefault(conn.topic, []).append(
                deserialize_message(bytes(data), message_class(conn.msgtype)))
        digests = {c.topic: c.digest for c in reader.connections}
    # Compared as messages: CDR padding bytes are not specified, so bytes may differ.
    assert got.keys() == sent.keys()
    for topic, msgs in sent.items():
        assert got[topic] == msgs, f'{topic}: every message in the bag, in order, intact'
    assert types[f'{ns}/planned_shell_trajectory'] == 'trajectory_msgs/msg/MultiDOFJointTrajectory'
    assert all(d == STORE.hash_rihs01(types[t]) for t, d in digests.items())

    # mcap + mcap_ros2 decoder, from the stored schemas.
    with open(bag / 'live_0.mcap', 'rb') as f:
        reader = make_reader(f, decoder_factories=[DecoderFactory()])
        decoded = {}
        qos = {}
        for _, channel, message, obj in reader.iter_decoded_messages():
            decoded.setdefault(channel.topic, []).append((message, obj))
            qos[channel.topic] = rec.parse_qos_yaml(channel.metadata['offered_qos_profiles'])
    odom = decoded[f'{ns}/odom']
    assert [o.header.stamp.nanosec for _, o in odom] == [
        (1_000_000 + i * 5_000_000) % 10**9 for i in range(n)], 'header stamps intact'
    assert odom[-1][1].pose.pose.position.x == pytest.approx(0.001 * (n - 1))
    assert all(m.log_time >= prev.log_time for (prev, _), (m, _) in zip(odom, odom[1:]))
    # On wall clock, as rosbag2: log_time = reception, publish_time = the publisher's source time.
    messages = [m for stream in decoded.values() for m, _ in stream]
    assert all(0 < m.publish_time <= m.log_time for m in messages)
    assert any(m.publish_time < m.log_time for m in messages), 'two distinct timestamps'
    joints = list(decoded[f'{ns}/planned_trajectory'][0][1].joint_names)
    assert joints == ['pendulum_q1', 'pendulum_q2']
    assert qos[f'{ns}/contact_path'][0].latched, 'the latched offer must be stored'
    assert not qos[f'{ns}/odom'][0].latched


def _exe(name):
    return str(Path(get_package_prefix('ros_sphere_robot')) / 'lib' / 'ros_sphere_robot' / name)


@pytest.mark.parametrize('name', ['mcap_recorder', 'mcap_player'])
def test_help_prints_usage_and_exits_zero(name):
    out = subprocess.run([_exe(name), '--help'], capture_output=True, text=True, timeout=60)
    assert out.returncode == 0 and out.stdout.startswith('usage:'), out.stderr


class _Streamer:
    """A 200 Hz odom publisher in this process, counting what it sent."""

    def __init__(self, context, ns):
        from rclpy.node import Node
        self.node = Node('streamer', namespace=ns, context=context)
        self.pub = self.node.create_publisher(Odometry, 'odom', STREAM)
        self.latched = self.node.create_publisher(PathMsg, 'contact_path', LATCHED)
        self.latched.publish(_path(3))
        self.sent = []
        self.executor = SingleThreadedExecutor(context=context)
        self.executor.add_node(self.node)

    def run(self, seconds, until=None):
        end = time.monotonic() + seconds
        next_t = time.monotonic()
        while time.monotonic() < end and not (until and until()):
            now = time.monotonic()
            if now >= next_t:
                msg = _stream_message('odom', len(self.sent))
                self.pub.publish(msg)
                self.sent.append((time.monotonic(), msg))
                next_t += 0.005
            self.executor.spin_once(timeout_sec=0.001)
        return bool(until and until())

    def subscribed(self):
        return self.pub.get_subscription_count() > 0

    def close(self):
        self.executor.shutdown()
        self.node.destroy_node()


def _start_recorder(bag, ns, *extra):
    env = dict(os.environ, PYTHONUNBUFFERED='1')
    return subprocess.Popen([_exe('mcap_recorder'), '-o', str(bag), *extra, '--ros-args',
                             '-r', f'__ns:={ns}', '-p', 'discovery_period_s:=0.1',
                             '-p', f'queue_depth:={QUEUE_DEPTH}'],
                            env=env, stdout=subprocess.PIPE, stderr=subprocess.STDOUT,
                            text=True)


def _flushed_both(bag, ns):
    """Return whether the recorder's last flush reported odom and contact_path messages."""
    try:
        meta = rec.read_metadata_yaml(bag)
    except rec.BagError:
        return False                  # not created yet
    counts = {t['topic_metadata']['name']: t['message_count']
              for t in meta['topics_with_message_count']}
    return bool(counts.get(f'{ns}/odom')) and bool(counts.get(f'{ns}/contact_path'))


@pytest.mark.parametrize('sig', [signal.SIGINT, signal.SIGTERM])
def test_sigint_and_sigterm_finish_a_complete_bag(ros_context, tmp_path, sig):
    ns = f'{NS}s{int(sig)}'
    bag = tmp_path / 'sig'
    streamer = _Streamer(ros_context, ns)
    proc = _start_recorder(bag, ns, '--flush-interval', '0.5')
    try:
        streamer.run(20.0, until=streamer.subscribed)
        assert streamer.subscribed(), 'the recorder never subscribed'
        # Recording, not only subscribed: on a loaded machine a subscribed recorder received
        # nothing for 1.7 s (test_shutdown.py). Its flushed metadata.yaml says when it has.
        assert streamer.run(120.0, until=lambda: _flushed_both(bag, ns)), \
            'the recorder never flushed odom and contact_path'
        streamer.run(1.0)
        proc.send_signal(sig)
        out, _ = proc.communicate(timeout=30)
    finally:
        if proc.poll() is None:
            proc.kill()
            proc.wait()
        streamer.close()
    assert proc.returncode == 0, out
    info = rec.read_bag_info(bag)
    assert info.complete, 'a signal must leave a finished bag with its summary'
    with Reader(bag) as reader:
        counts = {c.topic: c.msgcount for c in reader.connections}
    assert counts[f'{ns}/contact_path'] == 1, 'the latched path published before the start'
    recorded = [deserialize_message(m.data, Odometry)
                for m in rec.iter_messages(bag, [f'{ns}/odom'])]
    sent = [d for _, d in streamer.sent]
    assert len(recorded) > 100
    start = sent.index(recorded[0])
    assert recorded == sent[start:start + len(recorded)], 'a gap-free run of the stream'


def test_sigkill_keeps_every_flushed_message(ros_context, tmp_path):
    """
    A SIGKILLed recorder's bag holds at least what its last flush reported, gap-free.

    Each flush rewrites metadata.yaml with the counts of the messages then in closed chunks:
    that is the recorder's own statement of what a crash cannot lose. The test streams until
    it has seen two flushes report odom messages, kills the recorder right after reading the
    second report, and checks that everything reported is in the file. How much of the
    stream a kill loses in wall time depends on the machine's load (the recorder must get the
    CPU to flush): it is printed here, a figure, not a bound.
    """
    ns = NS + 'k'
    bag = tmp_path / 'killed'
    flush_s = 0.5
    streamer = _Streamer(ros_context, ns)
    proc = _start_recorder(bag, ns, '--flush-interval', str(flush_s), '--compression', 'none')
    reports = []

    def flushed_odom():
        try:
            meta = rec.read_metadata_yaml(bag)
        except rec.BagError:
            return False
        count = sum(t['message_count'] for t in meta.get('topics_with_message_count', [])
                    if t['topic_metadata']['name'] == f'{ns}/odom')
        if count and (not reports or count > reports[-1]):
            reports.append(count)
        return len(reports) >= 2
    try:
        streamer.run(60.0, until=streamer.subscribed)
        assert streamer.subscribed(), 'the recorder never subscribed'
        streamer.run(120.0, until=flushed_odom)
        assert len(reports) >= 2, f'the recorder reported {len(reports)} flush(es) of odom'
        kill_time = time.monotonic()
        proc.kill()
        proc.wait(timeout=30)
    finally:
        if proc.poll() is None:
            proc.kill()
            proc.wait()
        streamer.close()
    info = rec.read_bag_info(bag)
    assert not info.complete, 'SIGKILL leaves no summary'
    recorded = [deserialize_message(m.data, Odometry)
                for m in rec.iter_messages(bag, [f'{ns}/odom'])]
    sent = [d for _, d in streamer.sent]
    assert len(recorded) >= reports[-1], (
        f'the last flush reported {reports[-1]} odom messages, the killed bag holds '
        f'{len(recorded)}')
    start = sent.index(recorded[0])
    assert recorded == sent[start:start + len(recorded)], 'what was kept is gap-free and intact'
    lost_s = kill_time - streamer.sent[start + len(recorded) - 1][0]
    print(f'SIGKILL lost the last {lost_s:.3f} s of a 200 Hz stream (flush interval '
          f'{flush_s} s)', file=sys.stderr)
    recovered = rec.recover_bag(bag)
    assert recovered.complete
    with Reader(bag) as reader:
        assert reader.message_count == recovered.message_count


def test_topics_that_appear_later_and_only_the_robots_are_recorded(ros_context, tmp_path):
    from rclpy.node import Node
    ns = NS + 'late'
    recorder = McapRecorderNode([Parameter('bag_name', value=str(tmp_path / 'late')),
                                 Parameter('discovery_period_s', value=0.1)],
                                namespace=ns, context=ros_context)
    probe = Node('late_probe', context=ros_context)
    executor = SingleThreadedExecutor(context=ros_context)
    executor.add_node(recorder)
    executor.add_node(probe)
    _spin_until(executor, lambda: False, 0.5)
    mine = probe.create_publisher(Float64MultiArray, f'{ns}/effort_cmd', STREAM)
    other = probe.create_publisher(Float64MultiArray, f'{ns}x/effort_cmd', STREAM)
    assert _spin_until(executor, lambda: f'{ns}/effort_cmd' in recorder.recorded_topics, 60.0)
    # The recorder's reader matched with this writer before the messages (not a sleep).
    assert _spin_until(executor, lambda: mine.get_subscription_count() > 0, 30.0)
    for i in range(5):
        mine.publish(Float64MultiArray(data=[float(i), 0.0]))
        other.publish(Float64MultiArray(data=[float(i), 0.0]))
    _spin_until(executor, lambda: recorder.writer.message_count >= 5, 30.0)
    recorder.finish()
    executor.shutdown()
    recorder.destroy_node()
    probe.destroy_node()
    info = rec.read_bag_info(tmp_path / 'late')
    assert [t.name for t in info.topics] == [f'{ns}/effort_cmd'], (
        'a topic that appeared after the start is recorded; another namespace is not')
    assert info.message_count == 5


def test_the_next_recorder_recovers_a_killed_recorders_bag(ros_context, tmp_path, capfd):
    """After a SIGKILL the bag is made readable when a recorder next starts in that place."""
    writer = rec.BagWriter(tmp_path / 'src', rec.BagWriterOptions(compression='none'))
    channel = writer.add_topic(f'{NS}/odom', 'nav_msgs/msg/Odometry',
                               [rec.QosProfile(depth=10)])
    for i in range(20):
        writer.write(channel, serialize_message(_stream_message('odom', i)), 1_000 + i)
    writer.flush()
    out = tmp_path / 'bags'
    killed = out / 'rosbag2_2026_12_17-09_00_00' / 'bag'     # the launch file's layout
    shutil.copytree(writer.path, killed)      # what the OS holds after a SIGKILL
    writer.close()
    with pytest.raises(Exception):
        Reader(killed).open()
    node = McapRecorderNode(context=ros_context, parameter_overrides=[
        Parameter('output_dir', value=str(out)), Parameter('bag_subdir', value='bag')])
    try:
        assert rec.read_bag_info(killed).complete, 'recovered at the recorder start'
        with Reader(killed) as reader:
            assert reader.message_count == 20
        assert node.writer.path != killed and node.writer.path.name == 'bag'
        assert node.writer.path.parent.parent == out, 'a new run directory, the bag in it'
        said = [line for line in capfd.readouterr().err.splitlines() if str(killed) in line]
        assert len(said) == 1 and 'recovered' in said[0], said
    finally:
        node.finish()
        node.destroy_node()
