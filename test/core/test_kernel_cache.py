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

"""Compiled kernels are cached in the user cache directory, never in the source tree."""

import os
from pathlib import Path
import subprocess
import sys

PROBE = """
import numba
from ros_sphere_robot.core import kernel_cache
from ros_sphere_robot.core.actuator import ActuatorParams, applied_torque
before = kernel_cache.kernels_cached()
applied_torque(ActuatorParams(), [0.1, -0.2], [1.0, 2.0])   # compiles (or loads) a kernel
print(numba.config.CACHE_DIR, before, kernel_cache.kernels_cached(), kernel_cache.cache_dir())
"""


def _probe(env_update):
    env = {k: v for k, v in os.environ.items() if k != 'NUMBA_CACHE_DIR'}
    env.update(env_update)
    out = subprocess.run([sys.executable, '-c', PROBE], env=env, capture_output=True,
                         text=True, check=True, timeout=600).stdout.split()
    return out[0], out[1] == 'True', out[2] == 'True', out[3]


def test_the_cache_is_the_user_cache_and_first_use_fills_it(tmp_path):
    numba_dir, before, after, reported = _probe({'XDG_CACHE_HOME': str(tmp_path)})
    assert numba_dir == reported == str(tmp_path / 'ros_sphere_robot' / 'numba')
    assert not before, 'an empty cache holds no kernels'
    assert after, 'the compiled kernel is cached there'
    entries = list((tmp_path / 'ros_sphere_robot' / 'numba').glob('core_*/actuator.*.nbi'))
    assert entries, 'the index of the actuator kernel is in the user cache'
    # A second process finds them.
    _, before_again, _, _ = _probe({'XDG_CACHE_HOME': str(tmp_path)})
    assert before_again


def test_numba_cache_dir_set_by_the_user_wins(tmp_path):
    numba_dir, _, after, reported = _probe({'NUMBA_CACHE_DIR': str(tmp_path / 'mine'),
                                            'XDG_CACHE_HOME': str(tmp_path / 'xdg')})
    assert Path(numba_dir) == Path(reported) == tmp_path / 'mine'
    assert after and not (tmp_path / 'xdg').exists()
