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

"""Tests of :mod:`ros_sphere_robot.bag.qos`: profiles and their rosbag2 YAML, old and new."""

from bag_samples import LATCHED
import pytest
from ros_sphere_robot import bag as rec
from ros_sphere_robot.core.errors import InvalidInputError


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


def test_to_dict_is_the_rosbag2_version_9_mapping():
    profile = rec.QosProfile(depth=5, deadline_ns=1_500_000_000)
    infinite = {'sec': 9223372036, 'nsec': 854775807}
    assert profile.to_dict() == {
        'history': 'keep_last', 'depth': 5, 'reliability': 'reliable', 'durability': 'volatile',
        'deadline': {'sec': 1, 'nsec': 500_000_000}, 'lifespan': infinite,
        'liveliness': 'automatic', 'liveliness_lease_duration': infinite,
        'avoid_ros_namespace_conventions': False}
    assert rec.QosProfile.from_dict(profile.to_dict()) == profile


def test_empty_inputs_enum_values_and_bad_profiles():
    assert rec.qos_yaml(()) == ''
    assert rec.parse_qos_yaml('') == rec.parse_qos_yaml(None) == rec.parse_qos_yaml('[]') == ()
    q = rec.QosProfile(history=2, reliability='BEST_EFFORT', durability=1, liveliness=1)
    assert (q.history, q.reliability, q.durability, q.liveliness) == (
        'keep_all', 'best_effort', 'transient_local', 'automatic'), 'rmw enum values or names'
    for bad in ({'depth': -1}, {'depth': True}, {'depth': 1.5}, {'history': True},
                {'history': 9}):
        with pytest.raises(InvalidInputError):
            rec.QosProfile(**bad)
