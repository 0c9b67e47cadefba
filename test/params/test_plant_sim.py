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

"""params.plant_sim: PlantSimParams and InitialState validate defaults, bounds, cross-checks."""

import math

import numpy as np
import pytest

from ros_sphere_robot.core.errors import ParameterError
from ros_sphere_robot.core.parameters import from_flat, to_flat
from ros_sphere_robot.params.plant_sim import InitialState, PlantSimParams


def test_defaults_validate_and_round_trip():
    p = PlantSimParams()
    assert (p.publish_rate_hz, p.integration_step_s, p.method, p.publish_clock,
            p.lockstep, p.realtime_priority) == (200.0, 1e-3, 'rk4', False, False, 50)
    assert from_flat(PlantSimParams, to_flat(p)) == p
    assert from_flat(InitialState, to_flat(InitialState())) == InitialState()


def test_the_publication_period_must_be_whole_integration_steps():
    assert PlantSimParams(publish_rate_hz=250.0, integration_step_s=1e-3).publish_rate_hz == 250
    with pytest.raises(ParameterError, match=r'^PlantSimParams: the publication period '
                                             r'1/300\.0 Hz must be a whole number of '
                                             r'integration steps of 0\.001 s$'):
        PlantSimParams(publish_rate_hz=300.0)


@pytest.mark.parametrize('kwargs, message', [
    ({'method': 'euler'}, r"PlantSimParams\.method = 'euler' is not one of rk4, RK45"),
    ({'integration_step_s': 0.1}, r'integration_step_s = 0\.1 s is above its maximum 0\.01 s'),
    ({'seed': -1}, r'PlantSimParams\.seed = -1 is below its minimum 0'),
    ({'real_time_factor': 0.0}, r'real_time_factor = 0\.0 is below its minimum 0\.01'),
])
def test_plant_values_out_of_bounds_are_refused(kwargs, message):
    with pytest.raises(ParameterError, match=message):
        PlantSimParams(**kwargs)


def test_an_adaptive_method_is_accepted():
    assert PlantSimParams(method='RK45').method == 'RK45'


def test_initial_state_hanging_and_not():
    s = InitialState(position=(1.0, 2.0), omega=(0.0, 0.0, 0.5)).to_state()
    assert np.allclose(s.position, [1.0, 2.0]) and np.allclose(s.omega, [0.0, 0.0, 0.5])
    assert np.allclose(s.q, [0.0, 0.0]), 'hanging straight down under an upright shell'
    free = InitialState(pendulum_hanging=False, q=(0.1, -0.2), q_dot=(0.3, 0.0)).to_state()
    assert np.allclose(free.q, [0.1, -0.2]) and np.allclose(free.q_dot, [0.3, 0.0])


@pytest.mark.parametrize('kwargs, message', [
    ({'position': (0.0, 2e6)}, r'InitialState\.position\[1\] = 2000000\.0 m is above its '
                               r'maximum 1000000\.0 m'),
    ({'q': (0.0, 4.0)}, r'InitialState\.q\[1\] = 4\.0 rad is above its maximum '
                        + str(math.pi).replace('.', r'\.') + ' rad'),
    ({'omega': (0.0, 0.0)}, r'InitialState\.omega must have 3 elements, got 2'),
])
def test_initial_state_out_of_bounds_is_refused(kwargs, message):
    with pytest.raises(ParameterError, match=message):
        InitialState(**kwargs)
