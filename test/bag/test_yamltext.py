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

"""Tests of :mod:`ros_sphere_robot.bag.yamltext`: both emitters give what PyYAML reads back."""

from ros_sphere_robot.bag import yamltext
import yaml


def test_fast_yaml_parses_to_what_pyyaml_writes():
    data = {'a': 'plain', 'quote"d': "it's \"x\"\n\ttab é ✓ \x01", 'empty': '', 'n': 12,
            'neg': -3, 'yes': 'yes', 'num_str': '012', 'colon': 'a: b', 'dash': '- x',
            'f': [0.5, 1e-05, 1e16, float('inf')], 'b': [True, False, None],
            'nested': [[1, [2, {}]], {'k': [], 'm': {}}, {'x': {'y': [{'z': 1}]}}],
            'custom_data': {'/topic name': 'v'}}
    text = yamltext.fast_dump(data)
    assert yaml.safe_load(text) == yaml.safe_load(yamltext.dump(data)) == data


def test_dump_writes_repeated_mappings_out_without_aliases():
    shared = {'sec': 1, 'nsec': 2}
    text = yamltext.dump([{'deadline': shared, 'lifespan': shared}])
    assert '&' not in text and '*' not in text, 'no anchors, no aliases'
    assert yaml.safe_load(text) == [{'deadline': shared, 'lifespan': shared}]


def test_a_verbatim_mapping_is_indented_into_place():
    inner = yamltext.fast_dump({'name': '/odom', 'qos': [{'depth': 10}, {'depth': 1}]})
    text = yamltext.fast_dump({'topics': [{'topic_metadata': yamltext.Verbatim(inner),
                                           'message_count': 3}]})
    assert yaml.safe_load(text) == {'topics': [{
        'topic_metadata': {'name': '/odom', 'qos': [{'depth': 10}, {'depth': 1}]},
        'message_count': 3}]}
