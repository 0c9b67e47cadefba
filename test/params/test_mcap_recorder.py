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

"""params.mcap_recorder: RecorderParams validates its defaults, bounds and choices."""

import pytest

from ros_sphere_robot.core.errors import ParameterError
from ros_sphere_robot.core.parameters import from_flat, iter_specs, to_flat
from ros_sphere_robot.params.mcap_recorder import RecorderParams


def test_defaults_validate_and_round_trip():
    p = RecorderParams()
    assert (p.compression, p.queue_depth, p.chunk_size, p.fsync) == ('zstd', 1000, 262144, False)
    assert from_flat(RecorderParams, to_flat(p)) == p


def test_every_parameter_is_read_only():
    assert all(spec.read_only for *_, spec in iter_specs(RecorderParams))


def test_topic_patterns_are_split_on_commas_without_empty_ones():
    assert RecorderParams().topic_patterns == ['*', '/clock']
    assert RecorderParams().exclude_patterns == ['/rosout', '/parameter_events',
                                                 '*/_action/*']
    assert RecorderParams(topics=' odom, ,joint_states ,').topic_patterns == ['odom',
                                                                              'joint_states']
    assert RecorderParams(exclude='').exclude_patterns == []


@pytest.mark.parametrize('kwargs, message', [
    ({'compression': 'gzip'}, r"RecorderParams\.compression = 'gzip' is not one of none, "
                              r'zstd, lz4'),
    ({'chunk_size': 10}, r'RecorderParams\.chunk_size = 10 B is below its minimum 1024 B'),
    ({'take_period_s': 2.0}, r'take_period_s = 2\.0 s is above its maximum 1\.0 s'),
    ({'queue_depth': 0}, r'queue_depth = 0 is below its minimum 1'),
])
def test_values_out_of_bounds_are_refused(kwargs, message):
    with pytest.raises(ParameterError, match=message):
        RecorderParams(**kwargs)
