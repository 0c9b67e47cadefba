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

"""
The shipped parameter files (config/*.yaml) agree where two nodes must plan alike.

path_input solves goal poses with the same planner as the trajectory generator (its pose
candidates are rolled as the generator will roll them), so its ``plan.*``, ``reference.*``
and ``robot.*`` must equal the generator's ``limits.*``, ``reference.*`` and ``robot.*``: a
pose planned with other limits ends elsewhere. The files say "keep equal"; this checks it.
"""

from pathlib import Path

import pytest
import yaml

CONFIG = Path(__file__).resolve().parents[1] / 'config'


def _params(name):
    doc = yaml.safe_load((CONFIG / f'{name}.yaml').read_text())
    [(key, body)] = doc.items()
    assert key == f'/**/{name}', 'one section, for every namespace'
    return body['ros__parameters']


@pytest.mark.parametrize('ours, theirs', [('plan', 'limits'), ('reference', 'reference'),
                                          ('robot', 'robot')])
def test_path_input_plans_with_the_generators_limits_reference_options_and_robot(ours, theirs):
    path_input = _params('path_input')[ours]
    generator = _params('trajectory_generator')[theirs]
    assert path_input, f'path_input.yaml sets {ours}.*'
    for key, value in path_input.items():
        assert key in generator, f'trajectory_generator.yaml has no {theirs}.{key}'
        assert value == generator[key], (
            f'path_input {ours}.{key} = {value!r}, trajectory_generator {theirs}.{key} = '
            f'{generator[key]!r}')
    if ours != 'robot':       # path_input needs only the radius of the robot
        assert set(path_input) == set(generator), 'the same options, none left to a default'


def test_path_input_and_the_generator_roll_paths_in_the_same_mode():
    # path_input keeps every pose only in continuous mode; a generator in the other mode
    # would stop at each of hundreds of poses, or roll a simplified polyline continuously
    assert _params('path_input')['mode'] == _params('trajectory_generator')['mode']
