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

"""Options of the polyline reference generator (core/reference/options.py)."""

import pytest

from ros_sphere_robot.core.errors import ParameterError
from ros_sphere_robot.core.reference import ReferenceOptions


def test_reference_options_are_checked():
    with pytest.raises(ParameterError, match='swing_shape .* not one of beta44, optimised'):
        ReferenceOptions(swing_shape='no such swing')
    with pytest.raises(ParameterError, match='grid_points = 3 is below its minimum 9'):
        ReferenceOptions(grid_points=3)
    assert ReferenceOptions().swing_shape == 'optimised' and ReferenceOptions().auto_tack
