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

"""params.realtime: the realtime_priority field of the loop nodes."""

from dataclasses import dataclass

import pytest

from ros_sphere_robot.core.errors import ParameterError
from ros_sphere_robot.core.parameters import check_fields, iter_specs
from ros_sphere_robot.params.realtime import FIFO_PRIORITY_MAX, realtime_priority_param


@dataclass(frozen=True)
class Loop:
    """A loop node's parameters."""

    realtime_priority: int = realtime_priority_param()

    def __post_init__(self) -> None:
        check_fields(self)


def test_the_priority_field_is_a_read_only_int_in_the_fifo_range():
    [(name, tp, default, spec)] = list(iter_specs(Loop))
    assert (name, tp, default) == ('realtime_priority', int, 50)
    assert spec.read_only and (spec.low, spec.high) == (0, FIFO_PRIORITY_MAX) == (0, 99)
    assert Loop(0).realtime_priority == 0 and Loop(99).realtime_priority == 99
    with pytest.raises(ParameterError, match=r'Loop\.realtime_priority = 100 is above its '
                                             r'maximum 99'):
        Loop(100)
