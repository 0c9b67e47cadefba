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

"""What a reference gives (core/reference/samples.py)."""

import numpy as np
import pytest

from ros_sphere_robot.core.errors import InvalidInputError
from ros_sphere_robot.core.reference import sample_times
from ros_sphere_robot.core.reference.samples import ARRAY_FIELDS, merge_arrays


def test_sample_times_include_the_end():
    np.testing.assert_allclose(sample_times(1.0, 4.0), [0.0, 0.25, 0.5, 0.75, 1.0], atol=0.0)
    np.testing.assert_allclose(sample_times(0.3, 4.0), [0.0, 0.25, 0.3], atol=0.0,
                               err_msg='an end off the grid is appended')
    assert sample_times(0.0, 200.0).tolist() == [0.0]
    with pytest.raises(InvalidInputError, match='duration'):
        sample_times(-1.0, 200.0)
    with pytest.raises(InvalidInputError, match='rate_hz'):
        sample_times(1.0, 0.0)


def test_samples_arrays_and_their_merge_agree(polyline_traj):
    ts = np.linspace(-0.1, polyline_traj.duration + 0.1, 11)
    arrays = polyline_traj.sample_many(ts)
    assert len(arrays) == 11
    one = arrays.at(4)
    np.testing.assert_array_equal(one.state_array(), arrays.states()[4])
    np.testing.assert_allclose(one.to_state().to_array(), arrays.states()[4], atol=1e-15)
    even, odd = np.arange(0, 11, 2), np.arange(1, 11, 2)
    merged = merge_arrays(11, [(odd, polyline_traj.sample_many(ts[odd])),
                               (even, polyline_traj.sample_many(ts[even]))])
    for name in ARRAY_FIELDS:
        np.testing.assert_allclose(getattr(merged, name), getattr(arrays, name), atol=1e-12,
                                   err_msg=name)
