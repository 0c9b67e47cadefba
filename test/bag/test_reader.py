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
Tests of :mod:`ros_sphere_robot.bag.reader`: complete, killed and cut bags read back intact.

A file without summary (a killed writer) or cut anywhere is read up to its last complete
chunk, gap-free; paths name a bag directory or a bare ``.mcap`` file.
"""

import shutil

from bag_samples import encoder, odom, STORE, STREAM, TYPES, write_sample
import numpy as np
import pytest
from ros_sphere_robot import bag as rec
from rosbags.rosbag2 import Reader


def test_killed_writer_leaves_every_flushed_chunk_readable_and_recoverable(tmp_path):
    enc = encoder('nav_msgs/msg/Odometry')
    bag = tmp_path / 'killed'
    w = rec.BagWriter(bag, rec.BagWriterOptions(flush_interval_s=0.5, compression='none'))
    cid = w.add_topic('/robot1/odom', 'nav_msgs/msg/Odometry', [STREAM])
    w.flush_if_due(0)
    flushed = 0
    for i in range(1000):
        t_ns = i * 5_000_000
        w.write(cid, enc(odom(i)), t_ns)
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


def test_a_file_cut_anywhere_reads_up_to_its_last_complete_chunk(tmp_path):
    enc = encoder('nav_msgs/msg/Odometry')
    bag = tmp_path / 'whole'
    with rec.BagWriter(bag, rec.BagWriterOptions(chunk_size=4096, compression='none')) as w:
        cid = w.add_topic('/o', 'nav_msgs/msg/Odometry')
        for i in range(300):
            w.write(cid, enc(odom(i)), i * 5_000_000)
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


def test_a_bag_is_a_directory_or_a_bare_file(tmp_path):
    bag = tmp_path / 'r'
    write_sample(bag, n_odom=4)
    assert rec.resolve_bag_file(bag) == bag / 'r_0.mcap' == rec.resolve_bag_file(bag / 'r_0.mcap')
    loose = tmp_path / 'loose'
    loose.mkdir()
    shutil.copy(bag / 'r_0.mcap', loose / 'b.mcap')
    assert rec.resolve_bag_file(loose) == loose / 'b.mcap', 'no metadata.yaml: the first .mcap'
    (loose / 'metadata.yaml').write_text(': not yaml [')
    assert rec.resolve_bag_file(loose) == loose / 'b.mcap', 'a broken metadata.yaml is skipped'
    assert rec.read_bag_info(loose).message_count == 4 + 2 + 1
    with pytest.raises(rec.BagError, match='no MCAP bag'):
        rec.resolve_bag_file(tmp_path / 'missing')
    (tmp_path / 'text.mcap').write_text('not an mcap file')
    with pytest.raises(rec.BagError, match='not an MCAP file'):
        rec.read_bag_info(tmp_path / 'text.mcap')


def test_iter_decoded_hands_the_stored_schema_to_a_custom_decoder(tmp_path):
    bag = tmp_path / 'd'
    written = write_sample(bag, n_odom=3)
    pairs = list(rec.iter_decoded(bag, ['/robot1/joint_states'],
                                  decode=lambda name, schema, data: (name, schema, data)))
    assert [raw.data for raw, _ in pairs] == [d for topic, _, d in written
                                              if topic == '/robot1/joint_states']
    for raw, (type_name, schema, data) in pairs:
        assert type_name == raw.type == 'sensor_msgs/msg/JointState' and data == raw.data
        assert schema == TYPES.schema_text('sensor_msgs/msg/JointState')
