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

"""params.fat_controller: FatControllerParams validates its defaults and bounds."""

import pytest

from ros_sphere_robot.core.errors import ParameterError
from ros_sphere_robot.core.parameters import from_flat, iter_specs, to_flat
from ros_sphere_robot.params.fat_controller import FatControllerParams


def test_defaults_validate_and_round_trip():
    p = FatControllerParams()
    assert (p.rate_hz, p.state_timeout_s, p.trigger_on_state, p.odom_wait_s,
            p.max_plan_offset_m, p.realtime_priority) == (200.0, 0.05, True, 0.002, 0.1, 50)
    assert from_flat(FatControllerParams, to_flat(p)) == p


def test_the_rates_trigger_and_priority_are_read_only():
    read_only = {name for name, *_, spec in iter_specs(FatControllerParams) if spec.read_only}
    assert read_only == {'rate_hz', 'trigger_on_state', 'diagnostics_rate_hz',
                         'realtime_priority'}


@pytest.mark.parametrize('kwargs, message', [
    ({'rate_hz': 0.0}, r'FatControllerParams\.rate_hz = 0\.0 Hz is below its minimum 1\.0 Hz'),
    ({'odom_wait_s': 0.05}, r'odom_wait_s = 0\.05 s is above its maximum 0\.02 s'),
    ({'state_timeout_s': 0.0}, r'state_timeout_s = 0\.0 s is below its minimum 0\.001 s'),
    ({'trigger_on_state': 1}, r'trigger_on_state must be a bool, got 1'),
    ({'realtime_priority': 100}, r'realtime_priority = 100 is above its maximum 99'),
])
def test_values_out_of_bounds_are_refused(kwargs, message):
    with pytest.raises(ParameterError, match=message):
        FatControllerParams(**kwargs)
