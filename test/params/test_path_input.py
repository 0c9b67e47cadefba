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

"""params.path_input: the path_input node's own parameters validate their defaults and bounds."""

import math

import pytest

from ros_sphere_robot.core.errors import ParameterError
from ros_sphere_robot.core.parameters import from_flat, iter_specs, to_flat
from ros_sphere_robot.params.path_input import PathInputParams, PoseCorrectionParams


def test_defaults_validate_and_are_the_documented_ones():
    p = PathInputParams()
    assert (p.frame_id, p.odom_timeout_s, p.diagnostics_rate_hz, p.pose_solve_budget_s) == (
        'odom', 1.0, 1.0, 2.0)
    c = PoseCorrectionParams()
    assert (c.orientation_tolerance_rad, c.max_corrections, c.settle_speed_mps,
            c.settle_timeout_s) == (0.035, 3, 0.002, 3.0)
    for cls in (PathInputParams, PoseCorrectionParams):
        assert from_flat(cls, to_flat(cls())) == cls()


def test_every_field_has_a_unit_and_a_description():
    for cls in (PathInputParams, PoseCorrectionParams):
        for name, _tp, _default, spec in iter_specs(cls):
            assert spec.description.strip() and spec.unit is not None, name


def test_structural_fields_are_read_only():
    read_only = {name for name, *_, spec in iter_specs(PathInputParams) if spec.read_only}
    assert read_only == {'diagnostics_rate_hz'}


@pytest.mark.parametrize('cls, kwargs, message', [
    (PathInputParams, {'odom_timeout_s': 0.0}, 'PathInputParams.odom_timeout_s = 0.0 s is '
                                               'below its minimum 0.01 s'),
    (PathInputParams, {'pose_solve_budget_s': 601.0}, 'is above its maximum 600.0 s'),
    (PathInputParams, {'frame_id': 1}, 'PathInputParams.frame_id must be a string'),
    (PoseCorrectionParams, {'orientation_tolerance_rad': 4.0}, 'is above its maximum '
                                                               f'{math.pi!r} rad'),
    (PoseCorrectionParams, {'max_corrections': 21}, 'max_corrections = 21 is above its '
                                                    'maximum 20'),
    (PoseCorrectionParams, {'max_corrections': 1.5}, 'must be an integer'),
    (PoseCorrectionParams, {'settle_speed_mps': -0.1}, 'below its minimum 0.0 m/s'),
])
def test_values_out_of_bounds_are_refused_with_the_field_named(cls, kwargs, message):
    with pytest.raises(ParameterError, match=message.replace('.', r'\.')):
        cls(**kwargs)
