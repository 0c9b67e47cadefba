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
Tests of :mod:`ros_sphere_robot.bag.typelib`: schemas and hashes, checked against ``rosbags``.

The installed definitions (along ``AMENT_PREFIX_PATH``) give schemas that parse like, and RIHS01
hashes equal to, those of ``rosbags``' independent Jazzy type store; made-up install prefixes
show the search order.
"""

import json
import os

from bag_samples import STORE, TYPES
import pytest
from ros_sphere_robot import bag as rec
from ros_sphere_robot.bag.typelib import full_type_name, TypeLibrary
from ros_sphere_robot.core.errors import InvalidInputError
from rosbags.typesys import get_types_from_msg

STACK_TYPES = ['nav_msgs/msg/Path', 'geometry_msgs/msg/PoseStamped', 'nav_msgs/msg/Odometry',
               'trajectory_msgs/msg/JointTrajectory',
               'trajectory_msgs/msg/MultiDOFJointTrajectory', 'sensor_msgs/msg/JointState',
               'std_msgs/msg/Float64MultiArray', 'diagnostic_msgs/msg/DiagnosticArray',
               'visualization_msgs/msg/MarkerArray', 'rosgraph_msgs/msg/Clock']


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


def test_full_type_name_normalises_and_refuses_other_forms():
    assert full_type_name('nav_msgs/Odometry') == 'nav_msgs/msg/Odometry'
    assert full_type_name(' nav_msgs/msg/Odometry ') == 'nav_msgs/msg/Odometry'
    with pytest.raises(InvalidInputError):
        full_type_name('a/b/c/d')


def test_definitions_are_looked_up_along_the_prefixes_in_order(tmp_path, monkeypatch):
    # Two install prefixes with a made-up interface package: the first prefix holding a file
    # wins, a dependency may come from another one, and the default is AMENT_PREFIX_PATH.
    first, second = tmp_path / 'first', tmp_path / 'second'
    for prefix in (first, second):
        (prefix / 'share' / 'demo_msgs' / 'msg').mkdir(parents=True)
    (first / 'share/demo_msgs/msg/Pair.msg').write_text('Item a\nfloat64[2] b\n')
    (second / 'share/demo_msgs/msg/Pair.msg').write_text('int8 shadowed\n')
    (second / 'share/demo_msgs/msg/Item.msg').write_text('string name\n')
    (first / 'share/demo_msgs/msg/Pair.json').write_text(json.dumps({'type_hashes': [
        {'type_name': 'demo_msgs/msg/Item', 'hash_string': 'RIHS01_item'},
        {'type_name': 'demo_msgs/msg/Pair', 'hash_string': 'RIHS01_pair'}]}))
    lib = TypeLibrary([first, second])
    assert lib.schema_text('demo_msgs/Pair') == (
        'Item a\nfloat64[2] b\n\n' + '=' * 80 + '\nMSG: demo_msgs/Item\nstring name\n')
    assert lib.type_hash('demo_msgs/Pair') == 'RIHS01_pair', 'the entry of the type itself'
    with pytest.raises(rec.BagError, match='no .json definition of demo_msgs/msg/Item'):
        lib.type_hash('demo_msgs/msg/Item')
    monkeypatch.setenv('AMENT_PREFIX_PATH', os.pathsep.join([str(second), '', str(first)]))
    assert TypeLibrary().msg_text('demo_msgs/msg/Pair') == 'int8 shadowed\n'
