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

"""Tests of :mod:`ros_sphere_robot.bag.topics`: recorder patterns and player remappings."""

from ros_sphere_robot import bag as rec


def test_relative_patterns_are_taken_under_the_namespace():
    assert rec.expand_pattern('odom', '/robot1') == '/robot1/odom'
    assert rec.expand_pattern('odom', 'robot1/') == '/robot1/odom'
    assert rec.expand_pattern('*', '/') == '/*', 'in the root namespace'
    assert rec.expand_pattern('/clock', '/robot1') == '/clock', 'absolute patterns stay'


def test_a_star_crosses_namespace_levels_and_exclusions_win():
    patterns = ['*', '/clock']
    assert rec.topic_selected('/robot1/a/b/c', patterns, (), '/robot1'), '* also matches /'
    assert rec.topic_selected('/anything', ['*'], (), '/'), 'root namespace: every topic'
    assert not rec.topic_selected('/robot1/nav/_action/status', patterns, ['*/_action/*'],
                                  '/robot1')
    assert not rec.topic_selected('/clock', [], (), '/robot1'), 'no pattern: nothing'


def test_an_exact_remap_wins_then_the_longest_namespace():
    remaps = {'/a': '/x', '/a/b': '/y/', '/a/b/c': '/z'}
    assert rec.remap_topic('/a/b/c', remaps) == '/z'
    assert rec.remap_topic('/a/b/c/d', remaps) == '/z/d'
    assert rec.remap_topic('/a/b/d', remaps) == '/y/d'
    assert rec.remap_topic('/a/q', remaps) == '/x/q'
    assert rec.remap_topic('/ab/q', remaps) == '/ab/q', 'whole segments only'
    assert rec.remap_topic('/q', {}) == '/q'
