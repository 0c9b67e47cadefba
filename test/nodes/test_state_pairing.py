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

"""StatePairing: one state-triggered update per state, never on an older odom."""

import pytest

from ros_sphere_robot.nodes.common import StatePairing

pytestmark = pytest.mark.ros


def test_either_order_gives_one_update_per_state():
    p = StatePairing()
    assert not p.joints(5) and p.odom(5), 'joints first: the update waits for its odom'
    assert not p.odom(10) and p.joints(10), 'odom first: the update runs at the joints'
    assert not p.odom(10), 'a repeated odom is no second update'


def test_a_backlog_of_joints_is_answered_once_with_its_own_odom():
    p = StatePairing()
    p.odom(0)
    p.joints(0)
    assert not p.joints(5) and not p.joints(10), 'two joints before their odoms'
    assert not p.odom(5), 'odom 5 is older than the newest joints (10): no mixed update'
    assert p.odom(10), 'the newest pair'
    assert not p.odom(15), 'nothing is waiting'


def test_a_source_stamping_odom_later_still_updates_once_per_joints():
    p = StatePairing()
    assert not p.joints(100) and p.odom(101)
    assert not p.joints(200) and p.odom(201)
    assert not p.odom(202)


def test_an_odom_of_another_timeline_never_completes_a_state():
    """A rebooted plant: its clock starts at 0 again, its first joints before its first odom."""
    p = StatePairing(max_lead_ns=100_000_000)
    p.odom(43_000_000_000)
    assert p.joints(43_000_000_000), 'the old timeline pairs as usual'
    assert not p.joints(5_000_000), 'the stale odom 43 s ahead is not the robot now'
    assert p.odom(5_000_000), "the rebooted plant's own odom completes the state"
    assert not p.joints(10_000_000) and p.odom(10_100_000), 'a small lead still pairs'
