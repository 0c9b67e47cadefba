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
Round trips of the ROS-free bag writer through independent readers.

Messages are encoded from plain dicts with ``mcap_ros2``'s CDR encoder, written by
:class:`BagWriter`, and read back by ``rosbags`` (through metadata.yaml, with its own Jazzy type
store), by the ``mcap`` + ``mcap_ros2`` decoder (through the stored schemas) and by the
package's own readers. Also: chunking, flushing, options and topic registration.
"""

import datetime as dt

from bag_samples import encoder, LATCHED, odom, STORE, unfinished, write_sample
from mcap.reader import make_reader
from mcap_ros2.decoder import DecoderFactory
import numpy as np
import pytest
from ros_sphere_robot import bag as rec
from ros_sphere_robot.core.errors import InvalidInputError, ParameterError
from rosbags.rosbag2 import Reader
import yaml


def test_round_trip_through_three_independent_readers(tmp_path):
    bag = tmp_path / 'run'
    written = write_sample(bag)
    files = sorted(p.name for p in bag.iterdir())
    assert files == ['metadata.yaml', 'run_0.mcap'], files

    # 1. rosbags, through metadata.yaml, deserialising with its own Jazzy definitions.
    with Reader(bag) as reader:
        assert reader.message_count == len(written)
        conns = {c.topic: c for c in reader.connections}
        assert conns['/robot1/odom'].msgtype == 'nav_msgs/msg/Odometry'
        assert conns['/robot1/odom'].digest == STORE.hash_rihs01('nav_msgs/msg/Odometry')
        got = [(c.topic, t, bytes(d)) for c, t, d in reader.messages()]
        odoms = [STORE.deserialize_cdr(d, 'nav_msgs/msg/Odometry')
                 for topic, _, d in got if topic == '/robot1/odom']
    assert sorted(got) == sorted(written), 'rosbags must read back every message intact'
    x = np.array([o.pose.pose.position.x for o in odoms])
    assert np.allclose(x, 0.01 * np.arange(len(odoms))), 'decoded positions must survive'
    stamps = np.array([o.header.stamp.sec + 1e-9 * o.header.stamp.nanosec for o in odoms])
    assert np.allclose(np.diff(stamps), 0.005), 'header stamps at 200 Hz must survive'

    # 2. mcap + mcap_ros2 decoder, through the stored ros2msg schemas.
    with open(bag / 'run_0.mcap', 'rb') as f:
        reader = make_reader(f, decoder_factories=[DecoderFactory()])
        assert reader.get_header().profile == 'ros2'
        summary = reader.get_summary()
        assert summary.statistics.message_count == len(written), 'Statistics record required'
        for ch in summary.channels.values():
            assert ch.message_encoding == 'cdr'
            assert ch.metadata['topic_type_hash'].startswith('RIHS01_')
            assert yaml.safe_load(ch.metadata['offered_qos_profiles'])
        assert {s.encoding for s in summary.schemas.values()} == {'ros2msg'}
        decoded = [(c.topic, m.log_time, d) for _, c, m, d in reader.iter_decoded_messages()]
    assert len(decoded) == len(written)
    js = [d for topic, _, d in decoded if topic == '/robot1/joint_states']
    assert list(js[3].name) == ['pendulum_q1', 'pendulum_q2']
    assert js[3].position[0] == pytest.approx(0.6)
    latched = [d for topic, _, d in decoded if topic == '/robot1/contact_path'][0]
    assert [p.pose.position.x for p in latched.poses] == [0.0, 1.0, 2.0, 3.0, 4.0]

    # 3. The core's readers.
    own = [(m.topic, m.log_time_ns, m.data) for m in rec.iter_messages(bag)]
    assert own == sorted(written, key=lambda w: w[1]), 'log-time order, every byte intact'
    info = rec.read_bag_info(bag)
    assert info.complete and info.message_count == len(written)
    assert info.topic('/robot1/contact_path').offered_qos_profiles == (LATCHED,)
    assert info.topic('/robot1/odom').message_count == 600
    first, last = min(w[1] for w in written), max(w[1] for w in written)
    assert (info.starting_time_ns, info.duration_ns) == (first, last - first)
    window = list(rec.iter_messages(bag / 'run_0.mcap', topics=['/robot1/odom'],
                                    start_ns=first + 1_000_000, end_ns=first + 51_000_000))
    assert len(window) == 10, '10 odom messages at 5 ms in a 50 ms window (end exclusive)'
    dec = [d for _, d in rec.iter_decoded(bag, ['/robot1/odom'])]
    assert dec[-1].pose.pose.position.x == pytest.approx(5.99)


def test_chunk_size_bounds_unflushed_data(tmp_path):
    enc = encoder('nav_msgs/msg/Odometry')
    w = rec.BagWriter(tmp_path / 'c', rec.BagWriterOptions(chunk_size=16 * 1024,
                                                           compression='none'))
    cid = w.add_topic('/o', 'nav_msgs/msg/Odometry')
    data = enc(odom(0))
    for i in range(200):
        w.write(cid, data, i)
    readable = len(list(rec.iter_messages(w.file)))
    w.close()
    assert 200 - readable <= 16 * 1024 // len(data) + 1, (
        'without a flush, at most one chunk of messages may be pending')


def test_new_bag_dir_never_reuses_a_directory(tmp_path):
    now = dt.datetime(2026, 1, 2, 3, 4, 5)
    a = rec.new_bag_dir(tmp_path, 'run', now)
    b = rec.new_bag_dir(tmp_path, 'run', now)
    assert a.name == 'run_2026_01_02-03_04_05' and b.name == 'run_2026_01_02-03_04_05_1'
    rec.BagWriter(a).close()
    with pytest.raises(rec.BagError):
        rec.BagWriter(a)


def test_writer_options_are_validated():
    with pytest.raises(ParameterError, match='chunk_size'):
        rec.BagWriterOptions(chunk_size=10)
    with pytest.raises(ParameterError, match='flush_interval_s'):
        rec.BagWriterOptions(flush_interval_s=0.0)
    with pytest.raises(ParameterError, match='compression'):
        rec.BagWriterOptions(compression='gzip')


def test_topic_type_conflict_and_relative_names_are_refused(tmp_path):
    with rec.BagWriter(tmp_path / 'x') as w:
        cid = w.add_topic('/a', 'std_msgs/msg/Float64MultiArray')
        assert w.add_topic('/a', 'std_msgs/Float64MultiArray') == cid
        with pytest.raises(rec.BagError):
            w.add_topic('/a', 'nav_msgs/msg/Path')
        with pytest.raises(InvalidInputError):
            w.add_topic('relative', 'nav_msgs/msg/Path')


def test_times_starting_at_zero_are_summarised(tmp_path):
    with rec.BagWriter(tmp_path / 'z') as w:
        cid = w.add_topic('/c', 'rosgraph_msgs/msg/Clock')
        for k in range(3):
            w.write(cid, b'\x00\x01\x00\x00' + bytes(8), k * 1000)
    info = w.info()
    assert (info.starting_time_ns, info.duration_ns, info.message_count) == (0, 2000, 3), (
        'a simulated clock starts at 0: that is a time, not "no time"')


def test_each_flush_rewrites_metadata_yaml_with_the_counts_so_far(tmp_path):
    w, killed, written = unfinished(tmp_path, n_flushed=300, n_tail=40)
    try:
        meta = rec.read_metadata_yaml(killed)
        counts = {e['topic_metadata']['name']: e['message_count']
                  for e in meta['topics_with_message_count']}
        assert meta['message_count'] == 301 and counts == {'/robot1/contact_path': 1,
                                                           '/robot1/odom': 300}, (
            "a killed bag's metadata.yaml says what its last flush held, not 0 messages")
        assert meta['message_count'] == rec.read_bag_info(killed).message_count, (
            'and that is what the flushed chunks hold')
        assert meta['duration']['nanoseconds'] == written[300][1], 'last flushed log time'
        latched = meta['topics_with_message_count'][0]['topic_metadata']
        assert rec.parse_qos_yaml(latched['offered_qos_profiles']) == (LATCHED,), (
            'the QoS profiles (playback needs them) are in it, parsed as written')
        assert not list(killed.glob('*.tmp')), 'written through a temporary file, replaced'
    finally:
        w.close()
    final = rec.read_metadata_yaml(w.path)
    assert final['message_count'] == len(written), 'close() writes the final counts'


def test_flush_if_due_times_from_its_first_call_and_an_idle_writer_rewrites_nothing(tmp_path):
    t0 = 10**9
    with rec.BagWriter(tmp_path / 'f', rec.BagWriterOptions(flush_interval_s=0.5)) as w:
        meta = w.path / 'metadata.yaml'
        assert meta.is_file(), 'written at creation'
        assert not w.flush_if_due(t0), 'the first call only starts the timer'
        assert not w.flush_if_due(t0 + 499_999_999)
        assert w.flush_if_due(t0 + 500_000_000)
        assert not w.flush_if_due(t0 + 900_000_000), 'timed from the last flush'
        inode = meta.stat().st_ino
        w.flush()
        assert meta.stat().st_ino == inode, 'nothing new written: metadata.yaml is not replaced'
        w.write(w.add_topic('/c', 'rosgraph_msgs/msg/Clock'), bytes(12), 1)
        w.flush()
        assert meta.stat().st_ino != inode
        assert rec.read_metadata_yaml(w.path)['message_count'] == 1
