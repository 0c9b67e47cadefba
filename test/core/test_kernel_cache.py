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

import pytest

import ros_sphere_robot

#: The package's sources (with ``colcon build --symlink-install``, the installed package too).
SOURCES = Path(ros_sphere_robot.__file__).resolve().parent

PROBE = """
import numba
from ros_sphere_robot.core import kernel_cache
from ros_sphere_robot.core.actuator import ActuatorParams, applied_torque
before = kernel_cache.kernels_cached()
applied_torque(ActuatorParams(), [0.1, -0.2], [1.0, 2.0])   # compiles (or loads) a kernel
print(numba.config.CACHE_DIR, before, kernel_cache.kernels_cached(), kernel_cache.cache_dir())
"""

#: An executable's ``main`` (``run_node``) around a node that stops at once, as Ctrl-C does.
NODE = """
import os
import signal
import sys
from rclpy.node import Node
from ros_sphere_robot.nodes.runtime import run_node

class Probe(Node):
    def __init__(self):
        super().__init__('kernel_cache_probe')
        self.create_timer(0.01, lambda: os.kill(os.getpid(), signal.SIGINT))

sys.exit(run_node(Probe, ['kernel_cache_probe']))
"""
FIRST_START = 'first start: compiling the numerical kernels into'


def _env(env_update):
    env = {k: v for k, v in os.environ.items() if k != 'NUMBA_CACHE_DIR'}
    env.update(env_update)
    return env


def _probe(env_update):
    out = subprocess.run([sys.executable, '-c', PROBE], env=_env(env_update),
                         capture_output=True, text=True, check=True, timeout=600).stdout.split()
    return out[0], out[1] == 'True', out[2] == 'True', out[3]


def _start_node(env_update):
    """Run the probe node's executable body; return its log (stdout and stderr)."""
    res = subprocess.run([sys.executable, '-c', NODE], env=_env(env_update),
                         stdout=subprocess.PIPE, stderr=subprocess.STDOUT,
                         stdin=subprocess.DEVNULL, text=True, timeout=600)
    assert res.returncode == 0, res.stdout
    return res.stdout


def _compiled_in_sources():
    """Return ``{path: mtime [ns]}`` of every numba cache file under the package's sources."""
    return {p: p.stat().st_mtime_ns for pattern in ('*.nbi', '*.nbc')
            for p in SOURCES.rglob(pattern)}


def test_the_cache_is_the_user_cache_and_first_use_fills_it(tmp_path):
    in_sources = _compiled_in_sources()
    numba_dir, before, after, reported = _probe({'XDG_CACHE_HOME': str(tmp_path)})
    assert _compiled_in_sources() == in_sources, \
        f'a kernel compiled into an empty cache wrote (or rewrote) a cache file under {SOURCES}'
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


@pytest.mark.ros        # the executable's body, rclpy included, in a subprocess
def test_a_first_start_logs_one_line_that_it_compiles(tmp_path):
    cache = tmp_path / 'numba'
    cold = _start_node({'NUMBA_CACHE_DIR': str(cache)})
    said = [line for line in cold.splitlines() if FIRST_START in line]
    assert len(said) == 1, f'one first-start line wanted, with an empty cache:\n{cold}'
    assert str(cache) in said[0], 'the line names the cache it compiles into'
    _probe({'NUMBA_CACHE_DIR': str(cache)})              # a first start compiled into it
    warm = _start_node({'NUMBA_CACHE_DIR': str(cache)})
    assert FIRST_START not in warm, f'a later start compiles nothing and says nothing:\n{warm}'
