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

"""params.trajectory_generator: GeneratorParams validates its defaults and bounds."""

import pytest

from ros_sphere_robot.core.errors import ParameterError
from ros_sphere_robot.core.parameters import from_flat, iter_specs, to_flat
from ros_sphere_robot.params.trajectory_generator import GeneratorParams


def test_defaults_validate_and_round_trip():
    p = GeneratorParams()
    assert (p.sample_rate_hz, p.start_delay_s, p.replan_margin_s, p.max_points) == (
        200.0, 0.5, 0.3, 200000)
    assert from_flat(GeneratorParams, to_flat(p)) == p
    assert from_flat(GeneratorParams, {'sample_rate_hz': 100}).sample_rate_hz == 100.0


def test_only_the_diagnostics_rate_is_read_only():
    read_only = {name for name, *_, spec in iter_specs(GeneratorParams) if spec.read_only}
    assert read_only == {'diagnostics_rate_hz'}


@pytest.mark.parametrize('kwargs, message', [
    ({'sample_rate_hz': 0.5}, r'GeneratorParams\.sample_rate_hz = 0\.5 Hz is below its '
                              r'minimum 1\.0 Hz'),
    ({'max_points': 5}, r'GeneratorParams\.max_points = 5 is below its minimum 10'),
    ({'planning_budget_s': 0.0}, r'planning_budget_s = 0\.0 s is below its minimum 0\.001 s'),
    ({'start_delay_s': 11.0}, r'start_delay_s = 11\.0 s is above its maximum 10\.0 s'),
    ({'rest_speed_mps': float('nan')}, r'rest_speed_mps must be finite'),
])
def test_values_out_of_bounds_are_refused(kwargs, message):
    with pytest.raises(ParameterError, match=message):
        GeneratorParams(**kwargs)
