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

"""Tests of :mod:`ros_sphere_robot.bag.metadata`: metadata.yaml and the rosbag2 record."""

from bag_samples import LATCHED, STORE, write_sample
from mcap.reader import make_reader
import pytest
from ros_sphere_robot import bag as rec
from ros_sphere_robot.bag.metadata import metadata_dict, topic_metadata, write_metadata_yaml
import yaml


def test_metadata_yaml_is_valid_rosbag2_version_9(tmp_path):
    bag = tmp_path / 'meta'
    written = write_sample(bag, n_odom=10)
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


def test_metadata_yaml_round_trips_and_an_unreadable_one_raises(tmp_path):
    topic = rec.TopicInfo('/a', 'std_msgs/msg/String', 2, (LATCHED,), 'RIHS01_x')
    info = rec.BagInfo(path=tmp_path, files=(tmp_path / 'x_0.mcap',), starting_time_ns=5,
                       duration_ns=10, message_count=2, topics=(topic,), ros_distro='jazzy',
                       custom_data={'key': 'a: b'})
    assert info.topic('/a') is topic and info.end_time_ns == 15
    with pytest.raises(KeyError):
        info.topic('/b')
    write_metadata_yaml(info)
    assert sorted(p.name for p in tmp_path.iterdir()) == ['metadata.yaml'], 'no .tmp left'
    meta = rec.read_metadata_yaml(tmp_path)
    assert meta == metadata_dict(info), 'read back as written'
    assert meta['topics_with_message_count'][0]['topic_metadata'] == topic_metadata(topic)
    for text in ('rosbag2_bagfile_information: [unclosed', 'other: 1\n', '- a list\n'):
        (tmp_path / 'metadata.yaml').write_text(text)
        with pytest.raises(rec.BagError, match='cannot read'):
            rec.read_metadata_yaml(tmp_path)
    with pytest.raises(rec.BagError, match='cannot read'):
        rec.read_metadata_yaml(tmp_path / 'missing')
