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
store), by the ``mcap`` + ``mcap_ros2`` decoder (through the stored schemas) and by the core's
own readers. Schemas and type hashes are checked against ``rosbags``' independent Jazzy store.
"""

import datetime as dt
import os
import shutil

from mcap.reader import make_reader
from mcap_ros2._dynamic import serialize_dynamic
from mcap_ros2.decoder import DecoderFactory
import numpy as np
import pytest
from ros_sphere_robot.core import recording as rec
from ros_sphere_robot.core.errors import InvalidInputError, ParameterError
from rosbags.rosbag2 import Reader
from rosbags.typesys import get_types_from_msg, get_typestore, Stores
import yaml

TYPES = rec.TypeLibrary()
STORE = get_typestore(Stores.ROS2_JAZZY)
STACK_TYPES = ['nav_msgs/msg/Path', 'geometry_msgs/msg/PoseStamped', 'nav_msgs/msg/Odometry',
               'trajectory_msgs/msg/JointTrajectory',
               'trajectory_msgs/msg/MultiDOFJointTrajectory', 'sensor_msgs/msg/JointState',
               'std_msgs/msg/Float64MultiArray', 'diagnostic_msgs/msg/DiagnosticArray',
               'visualization_msgs/msg/MarkerArray', 'rosgraph_msgs/msg/Clock']
LATCHED = rec.QosProfile(depth=1, durability='transient_local')
STREAM = rec.QosProfile(depth=100)


def _encoder(type_name):
    return serialize_dynamic(type_name, TYPES.schema_text(type_name))[type_name]


def _odom(i):
    return {'header': {'stamp': {'sec': i // 200, 'nanosec': (i % 200) * 5_000_000},
                       'frame_id': 'odom'},
            'child_frame_id': 'base_link',
            'pose': {'pose': {'position': {'x': 0.01 * i, 'y': -0.02 * i, 'z': 0.2},
                              'orientation': {'w': 1.0}}},
            'twist': {'twist': {'linear': {'x': 0.5}, 'angular': {'y': 2.5}}}}


def _write_sample(bag_dir, n_odom=600, options=None):
    """Write odom at 200 Hz, joint_states, and one latched path; return what was written."""
    written = []
    enc_odom = _encoder('nav_msgs/msg/Odometry')
    enc_js = _encoder('sensor_msgs/msg/JointState')
    enc_path = _encoder('nav_msgs/msg/Path')
    t0 = 1_700_000_000_000_000_000
    with rec.BagWriter(bag_dir, options) as w:
        c_path = w.add_topic('/robot1/contact_path', 'nav_msgs/msg/Path', [LATCHED])
        c_odom = w.add_topic('/robot1/odom', 'nav_msgs/Odometry', [STREAM])
        c_js = w.add_topic('/robot1/joint_states', 'sensor_msgs/msg/JointState', [STREAM])
        path = {'header': {'frame_id': 'odom'}, 'poses': [
            {'header': {'frame_id': 'odom'}, 'pose': {'position': {'x': float(k)}}}
            for k in range(5)]}
        data = enc_path(path)
        w.write(c_path, data, t0, t0 - 1000)
        written.append(('/robot1/contact_path', t0, data))
        for i in range(n_odom):
            t = t0 + 1_000_000 + i * 5_000_000
            data = enc_odom(_odom(i))
            w.write(c_odom, data, t)
            written.append(('/robot1/odom', t, data))
            if i % 2 == 0:
                js = {'header': {'stamp': {'sec': i // 200}}, 'name': ['pendulum_q1',
                                                                       'pendulum_q2'],
                      'position': [0.1 * i, -0.1 * i], 'velocity': [1.0, 2.0],
                      'effort': [0.3, -0.4]}
                data = enc_js(js)
                w.write(c_js, data, t + 10)
                written.append(('/robot1/joint_states', t + 10, data))
    return written


def test_schema_text_is_rosbag2s_concatenation_and_parses_like_the_jazzy_store():
    text = TYPES.schema_text('nav_msgs/msg/Odometry')
    own = (TYPES.msg_text('nav_msgs/msg/Odometry'))
    assert text.startswith(own), "the schema must open with the type's own .msg text"
    parts = text.split('\n' + '=' * 80 + '\n')
    names = [p.split('\n', 1)[0] for p in parts[1:]]
    assert all(n.startswith('MSG: ') and '/msg/' not in n for n in names), names
    deps = [n[5:] for n in names]
    assert len(deps) == len(set(deps)), 'each dependency appears exactly once'
    assert set(deps) == {'geometry_msgs/PoseWithCovariance', 'geometry_msgs/Pose',
                         'geometry_msgs/Point', 'geometry_msgs/Quaternion',
                         'geometry_msgs/TwistWithCovariance', 'geometry_msgs/Twist',
                         'geometry_msgs/Vector3', 'std_msgs/Header', 'builtin_interfaces/Time'}
    # Depth-first in sorted order, as rosbag2's LocalMessageDefinitionSource emits them.
    assert deps[:4] == ['geometry_msgs/PoseWithCovariance', 'geometry_msgs/Pose',
                        'geometry_msgs/Point', 'geometry_msgs/Quaternion'], deps
    for type_name in STACK_TYPES:
        parsed = get_types_from_msg(TYPES.schema_text(type_name), type_name)
        for name, (consts, fields) in parsed.items():
            ref_consts, ref_fields = STORE.fielddefs[name]
            assert [f[0] for f in fields] == [f[0] for f in ref_fields], (
                f'{name}: field names parsed from our schema differ from the Jazzy store')
            assert [c[0] for c in consts] == [c[0] for c in ref_consts], name


@pytest.mark.parametrize('type_name', STACK_TYPES)
def test_type_hash_matches_an_independent_rihs01_computation(type_name):
    assert TYPES.type_hash(type_name) == STORE.hash_rihs01(type_name), (
        "the RIHS01 hash read from the installed .json must equal rosbags' computed one")


def test_unknown_type_and_bad_names_raise():
    with pytest.raises(rec.BagError):
        TYPES.schema_text('nosuch_msgs/msg/Thing')
    with pytest.raises(InvalidInputError):
        TYPES.msg_text('Odometry')


def test_round_trip_through_three_independent_readers(tmp_path):
    bag = tmp_path / 'run'
    written = _write_sample(bag)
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


def test_metadata_yaml_is_valid_rosbag2_version_9(tmp_path):
    bag = tmp_path / 'meta'
    written = _write_sample(bag, n_odom=10)
    meta = yaml.safe_load((bag / 'metadata.yaml').read_text())['rosbag2_bagfile_information']
    assert meta['version'] == 9 and meta['storage_identifier'] == 'mcap'
    assert set(meta) == {'version', 'storage_identifier', 'duration', 'starting_time',
                         'message_count', 'topics_with_message_count', 'compression_format',
                         'compression_mode', 'relative_file_paths', 'files', 'custom_data',
                         'ros_distro'}
    assert meta['message_count'] == len(written)
    assert meta['relative_file_paths'] == ['meta_0.mcap']
    assert meta['files'][0]['message_count'] == len(written)
    assert isinstance(meta['duration']['nanoseconds'], int)
    assert isinstance(meta['starting_time']['nanoseconds_since_epoch'], int)
    assert isinstance(meta['custom_data'], dict) and meta['ros_distro'] == 'jazzy'
    for entry in meta['topics_with_message_count']:
        tm = entry['topic_metadata']
        assert set(tm) == {'name', 'type', 'serialization_format', 'offered_qos_profiles',
                           'type_description_hash'}
        assert tm['serialization_format'] == 'cdr'
        qos = tm['offered_qos_profiles']
        assert isinstance(qos, list), 'version 9 stores the QoS as a YAML sequence'
        assert qos[0]['reliability'] == 'reliable' and qos[0]['history'] == 'keep_last'
        assert qos[0]['deadline'] == {'sec': 9223372036, 'nsec': 854775807}
        assert tm['type_description_hash'] == STORE.hash_rihs01(tm['type'])
    counts = {e['topic_metadata']['name']: e['message_count']
              for e in meta['topics_with_message_count']}
    assert counts == {'/robot1/contact_path': 1, '/robot1/odom': 10, '/robot1/joint_states': 5}
    with open(bag / 'meta_0.mcap', 'rb') as f:
        records = {m.name: m.metadata for m in make_reader(f).iter_metadata()}
    inner = yaml.safe_load(records['rosbag2']['serialized_metadata'])
    assert inner['version'] == 9 and inner['message_count'] == len(written)


def test_killed_writer_leaves_every_flushed_chunk_readable_and_recoverable(tmp_path):
    enc = _encoder('nav_msgs/msg/Odometry')
    bag = tmp_path / 'killed'
    w = rec.BagWriter(bag, rec.BagWriterOptions(flush_interval_s=0.5, compression='none'))
    cid = w.add_topic('/robot1/odom', 'nav_msgs/msg/Odometry', [STREAM])
    w.flush_if_due(0)
    flushed = 0
    for i in range(1000):
        t_ns = i * 5_000_000
        w.write(cid, enc(_odom(i)), t_ns)
        if w.flush_if_due(t_ns):
            flushed = i + 1
    # Simulate SIGKILL: snapshot the file as the OS holds it, never calling close().
    snapshot = tmp_path / 'crash' / 'crash_0.mcap'
    snapshot.parent.mkdir()
    shutil.copy(w.file, snapshot)
    w.close()
    lost = 1000 - flushed
    assert flushed > 0 and lost <= 100, (
        f'with a 0.5 s flush interval at 200 Hz at most 100 messages may be unflushed: {lost}')
    info = rec.read_bag_info(snapshot)
    assert not info.complete, 'a killed writer leaves no summary'
    got = list(rec.iter_messages(snapshot))
    assert len(got) == flushed, 'every message of every flushed chunk must be readable'
    assert [m.log_time_ns for m in got] == [i * 5_000_000 for i in range(flushed)]
    recovered = rec.recover_bag(snapshot.parent)
    assert recovered.complete and recovered.message_count == flushed
    with Reader(snapshot.parent) as reader:
        assert reader.message_count == flushed, 'after recovery rosbags reads the bag'
        assert reader.connections[0].digest == STORE.hash_rihs01('nav_msgs/msg/Odometry')


def test_chunk_size_bounds_unflushed_data(tmp_path):
    enc = _encoder('nav_msgs/msg/Odometry')
    w = rec.BagWriter(tmp_path / 'c', rec.BagWriterOptions(chunk_size=16 * 1024,
                                                           compression='none'))
    cid = w.add_topic('/o', 'nav_msgs/msg/Odometry')
    data = enc(_odom(0))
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


def test_qos_yaml_round_trip_and_legacy_integers():
    profiles = (LATCHED, rec.QosProfile(history='keep_all', reliability='best_effort',
                                        deadline_ns=250_000_000))
    assert rec.parse_qos_yaml(rec.qos_yaml(profiles)) == profiles
    legacy = ('- history: 1\n  depth: 5\n  reliability: 2\n  durability: 1\n'
              '  deadline: {sec: 2147483647, nsec: 4294967295}\n  lifespan: {sec: 0, nsec: 0}\n'
              '  liveliness: 1\n  liveliness_lease_duration: {sec: 0, nsec: 0}\n'
              '  avoid_ros_namespace_conventions: false\n')
    (q,) = rec.parse_qos_yaml(legacy)
    assert (q.history, q.depth, q.reliability, q.durability) == ('keep_last', 5, 'best_effort',
                                                                 'transient_local')
    assert q.deadline_ns == rec.INFINITE_NS, 'Fast DDS Foxy infinity means infinite'
    assert q.latched
    with pytest.raises(InvalidInputError):
        rec.QosProfile(reliability='sometimes')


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


def test_playback_schedule_keeps_original_timing_scaled_by_rate():
    msgs = [rec.RawMessage('/t', 'std_msgs/msg/Float64MultiArray', 10_000_000_000 + k * 10**8,
                           0, b'') for k in range(5)]
    events = list(rec.playback_events(msgs, start_ns=10_000_000_000, rate=2.0,
                                      clock_period_ns=50_000_000, time_offset_s=1.0))
    published = [e for e in events if e.message is not None]
    assert [e.due_s for e in published] == pytest.approx([1.0, 1.05, 1.1, 1.15, 1.2]), (
        '0.1 s apart in the bag, played twice as fast, is 0.05 s apart on the wall clock')
    ticks = [e for e in events if e.message is None]
    assert [e.bag_time_ns - 10_000_000_000 for e in ticks] == [k * 50_000_000 for k in range(9)]
    dues = [e.due_s for e in events]
    assert dues == sorted(dues), 'events come in time order'
    with pytest.raises(InvalidInputError):
        list(rec.playback_events(msgs, 0, rate=0.0))


def test_times_starting_at_zero_are_summarised(tmp_path):
    with rec.BagWriter(tmp_path / 'z') as w:
        cid = w.add_topic('/c', 'rosgraph_msgs/msg/Clock')
        for k in range(3):
            w.write(cid, b'\x00\x01\x00\x00' + bytes(8), k * 1000)
    info = w.info()
    assert (info.starting_time_ns, info.duration_ns, info.message_count) == (0, 2000, 3), (
        'a simulated clock starts at 0: that is a time, not "no time"')


def test_a_file_cut_anywhere_reads_up_to_its_last_complete_chunk(tmp_path):
    enc = _encoder('nav_msgs/msg/Odometry')
    bag = tmp_path / 'whole'
    with rec.BagWriter(bag, rec.BagWriterOptions(chunk_size=4096, compression='none')) as w:
        cid = w.add_topic('/o', 'nav_msgs/msg/Odometry')
        for i in range(300):
            w.write(cid, enc(_odom(i)), i * 5_000_000)
    data = (bag / 'whole_0.mcap').read_bytes()
    rng = np.random.default_rng(7)
    previous = -1
    for n, cut in enumerate(sorted(rng.integers(8, len(data), 25))):
        part = tmp_path / f'cut{n}.mcap'
        part.write_bytes(data[:cut])
        got = [m.log_time_ns for m in rec.iter_messages(part)]
        assert got == [i * 5_000_000 for i in range(len(got))], 'a gap-free prefix'
        assert len(got) >= previous, 'a longer file never holds fewer messages'
        previous = len(got)
        assert rec.read_bag_info(part).message_count == len(got)


def _unfinished(tmp_path, n_flushed=300, n_tail=40):
    """
    Return (live writer, copy of its bag as SIGKILL leaves it, messages written).

    ``n_flushed`` odom messages and one latched path are flushed, ``n_tail`` more written but
    not; the copy (a directory of the same name elsewhere) is what the OS holds at that point,
    and nobody holds it, like the bag of a killed recorder.
    """
    enc, enc_path = _encoder('nav_msgs/msg/Odometry'), _encoder('nav_msgs/msg/Path')
    w = rec.BagWriter(tmp_path / 'live' / 'run', rec.BagWriterOptions(compression='none'))
    c_path = w.add_topic('/robot1/contact_path', 'nav_msgs/msg/Path', [LATCHED])
    c_odom = w.add_topic('/robot1/odom', 'nav_msgs/msg/Odometry', [STREAM])
    written = [('/robot1/contact_path', 0, enc_path({'header': {'frame_id': 'odom'}}))]
    w.write(c_path, written[0][2], 0)
    for i in range(n_flushed + n_tail):
        if i == n_flushed:
            w.flush()
        written.append(('/robot1/odom', 1_000 + i * 5_000_000, enc(_odom(i))))
        w.write(c_odom, written[-1][2], written[-1][1])
    killed = tmp_path / 'killed' / 'run'
    shutil.copytree(w.path, killed)
    return w, killed, written


def test_each_flush_rewrites_metadata_yaml_with_the_counts_so_far(tmp_path):
    w, killed, written = _unfinished(tmp_path, n_flushed=300, n_tail=40)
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


def test_fast_yaml_parses_to_what_pyyaml_writes():
    data = {'a': 'plain', 'quote"d': "it's \"x\"\n\ttab é ✓ \x01", 'empty': '', 'n': 12,
            'neg': -3, 'yes': 'yes', 'num_str': '012', 'colon': 'a: b', 'dash': '- x',
            'f': [0.5, 1e-05, 1e16, float('inf')], 'b': [True, False, None],
            'nested': [[1, [2, {}]], {'k': [], 'm': {}}, {'x': {'y': [{'z': 1}]}}],
            'custom_data': {'/topic name': 'v'}}
    text = rec._fast_dump(data)
    assert yaml.safe_load(text) == yaml.safe_load(rec._dump(data)) == data


def test_open_bag_recovers_an_abandoned_bag_for_every_reader(tmp_path):
    w, killed, written = _unfinished(tmp_path, n_flushed=300, n_tail=40)
    w.close()
    with pytest.raises(Exception):
        Reader(killed).open()  # what issue 12 found: rosbags cannot open it as it is
    opened = rec.open_bag(killed)
    assert opened.recovered and opened.info.complete
    assert opened.info.message_count == 301
    assert 'recovered' in opened.note and '301 messages kept' in opened.note, opened.note
    assert [(m.topic, m.log_time_ns, m.data) for m in rec.iter_messages(killed)] == \
        written[:301], 'every flushed message kept, intact and in order; the tail is lost'
    with Reader(killed) as reader:
        assert reader.message_count == 301, 'rosbags opens it after recovery'
        assert {c.topic: c.msgcount for c in reader.connections} == {
            '/robot1/contact_path': 1, '/robot1/odom': 300}
    with open(killed / 'run_0.mcap', 'rb') as f:
        assert sum(1 for _ in make_reader(f).iter_messages()) == 301, 'and so does mcap'
    again = rec.open_bag(killed)
    assert not again.recovered and again.note == '', 'a finished bag is opened as it is'


def test_a_bag_being_recorded_is_read_but_never_rewritten(tmp_path):
    w, _, written = _unfinished(tmp_path, n_flushed=200, n_tail=10)
    try:
        assert rec.bag_in_use(w.path), 'the live writer holds its file'
        before = w.file.read_bytes()
        opened = rec.open_bag(w.path)
        assert not opened.recovered and opened.info.message_count == 201
        assert 'still being recorded' in opened.note, opened.note
        assert w.file.read_bytes() == before, 'a live bag is not touched'
        with pytest.raises(rec.BagError, match='being written'):
            rec.recover_bag(w.path)
        assert len(list(rec.iter_messages(w.path))) == 201, 'what is flushed is readable'
    finally:
        w.close()
    assert not rec.bag_in_use(w.path), 'close() releases it'
    assert rec.read_bag_info(w.path).message_count == len(written), 'the writer went on intact'


def test_an_unwritable_unfinished_bag_is_read_without_writing(tmp_path, monkeypatch):
    w, killed, _ = _unfinished(tmp_path, n_flushed=100, n_tail=10)
    w.close()
    before = sorted((p.name, p.read_bytes()) for p in killed.iterdir())
    real_access = os.access
    # A read-only directory (tests run as root, for whom chmod does not make one).
    monkeypatch.setattr(os, 'access', lambda path, mode, **kw: (
        mode & os.W_OK == 0 and real_access(path, mode, **kw)))
    opened = rec.open_bag(killed)
    assert not opened.recovered and not opened.info.complete
    assert 'cannot be recovered' in opened.note and 'read-only' in opened.note, opened.note
    assert sorted((p.name, p.read_bytes()) for p in killed.iterdir()) == before, (
        'nothing written, no temporary file left')
    assert len(list(rec.iter_messages(killed))) == opened.info.message_count == 101
    assert not rec.open_bag(killed, recover=False).recovered


def test_a_recorder_start_recovers_only_its_own_abandoned_bags(tmp_path):
    """recover_abandoned_bags: its prefix's killed bags; never a live, finished or other bag."""
    w, killed, _ = _unfinished(tmp_path, n_flushed=50, n_tail=5)
    w.close()
    bags = tmp_path / 'bags'
    shutil.copytree(killed, bags / 'robot1_2026_12_17-10_00_00')
    shutil.copytree(killed, bags / 'robot2_2026_12_17-10_00_00')       # another robot's
    finished = rec.BagWriter(bags / 'robot1_2026_12_17-11_00_00')
    finished.write(finished.add_topic('/robot1/odom', 'nav_msgs/msg/Odometry', [STREAM]),
                   _encoder('nav_msgs/msg/Odometry')(_odom(0)), 1)
    finished.close()
    live = rec.BagWriter(bags / 'robot1_2026_12_17-12_00_00')
    try:
        live.write(live.add_topic('/robot1/odom', 'nav_msgs/msg/Odometry', [STREAM]),
                   _encoder('nav_msgs/msg/Odometry')(_odom(0)), 1)
        live.flush()
        before = {p: p.read_bytes() for p in (live.file, finished.file)}
        notes = rec.recover_abandoned_bags(bags, 'robot1')
        assert len(notes) == 1 and 'robot1_2026_12_17-10_00_00' in notes[0], notes
        assert 'recovered' in notes[0] and '51 messages kept' in notes[0], notes[0]
        assert rec.read_bag_info(bags / 'robot1_2026_12_17-10_00_00').complete
        with Reader(bags / 'robot1_2026_12_17-10_00_00') as reader:
            assert reader.message_count == 51, 'rosbags opens it'
        assert not rec.read_bag_info(bags / 'robot2_2026_12_17-10_00_00').complete, (
            "another prefix's bag is that recorder's to recover")
        assert {p: p.read_bytes() for p in before} == before, 'live and finished: untouched'
        assert rec.recover_abandoned_bags(bags, 'robot1') == [], 'nothing left to recover'
        assert rec.recover_abandoned_bags(tmp_path / 'none', 'robot1') == []
    finally:
        live.close()
