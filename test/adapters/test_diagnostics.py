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

"""adapters/diagnostics.py: DiagnosticStatus and DiagnosticArray built from plain values."""

from builtin_interfaces.msg import Time
import pytest
from ros_sphere_robot.adapters.diagnostics import (array_to_msg, ERROR, LEVEL_NAMES, OK,
                                                   STALE, status_to_msg, values_from_status,
                                                   WARN)
from ros_sphere_robot.core.errors import InvalidInputError


def test_a_status_carries_its_level_name_message_and_ordered_values():
    st = status_to_msg('/robot1/plant_sim: loop', WARN, 'odom at 150 Hz',
                       {'rate_hz': 150.0, 'stale': False, 'count': 3}, hardware_id='robot1')
    assert st.level == bytes([WARN]) and st.name == '/robot1/plant_sim: loop'
    assert st.message == 'odom at 150 Hz' and st.hardware_id == 'robot1'
    assert [kv.key for kv in st.values] == ['rate_hz', 'stale', 'count']
    values = values_from_status(st)
    assert float(values['rate_hz']) == 150.0 and values['count'] == '3'
    assert {OK, WARN, ERROR, STALE} == set(LEVEL_NAMES)


def test_a_bad_level_is_refused_by_name():
    with pytest.raises(InvalidInputError, match='diagnostic level'):
        status_to_msg('x', 7, 'y', {})


def test_the_array_is_stamped_and_keeps_the_order():
    a = status_to_msg('a', OK, '', {})
    b = status_to_msg('b', ERROR, 'broken', {})
    msg = array_to_msg(Time(sec=5, nanosec=6), [a, b])
    assert (msg.header.stamp.sec, msg.header.stamp.nanosec) == (5, 6)
    assert [s.name for s in msg.status] == ['a', 'b']
