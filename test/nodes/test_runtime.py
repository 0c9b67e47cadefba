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
nodes.runtime: how an executable runs its node.

``run_node``: an error raised while the context shuts down is a stop; any other is a failure.
``limit_blas_threads``: every loaded BLAS library runs on the threads asked for.
"""

import json
import os
import subprocess
import sys
import textwrap

import pytest

pytestmark = pytest.mark.ros

_SCRIPT = textwrap.dedent('''
    import sys
    import rclpy
    from rclpy.node import Node
    from ros_sphere_robot.nodes.runtime import run_node

    SHUTDOWN_FIRST = sys.argv[1] == 'shutdown'

    class Faulty(Node):
        """A node whose timer raises, after shutting the context down or not."""

        def __init__(self):
            super().__init__('faulty')
            self.create_timer(0.05, self._on_timer)

        def _on_timer(self):
            if SHUTDOWN_FIRST:
                rclpy.shutdown()  # what SIGINT / SIGTERM does before the executor's take
            raise RuntimeError('Unable to convert call argument')

    sys.exit(run_node(Faulty, ['faulty']))
''')


def _run(mode):
    return subprocess.run([sys.executable, '-c', _SCRIPT, mode], capture_output=True,
                          text=True, timeout=60)


def test_an_error_during_shutdown_is_a_clean_stop():
    res = _run('shutdown')
    assert res.returncode == 0, res.stderr
    assert 'faulty: stopped during shutdown (RuntimeError' in res.stderr
    assert 'Traceback' not in res.stderr


def test_an_error_while_running_is_a_failure():
    res = _run('running')
    assert res.returncode != 0
    assert 'RuntimeError: Unable to convert call argument' in res.stderr


_BLAS = textwrap.dedent("""
    import json
    import numpy, scipy.linalg  # noqa: F401 - their BLAS libraries are loaded
    from threadpoolctl import threadpool_info
    from ros_sphere_robot.nodes.runtime import limit_blas_threads

    before = {i['filepath']: i['num_threads'] for i in threadpool_info()
              if i['user_api'] == 'blas'}
    limited = limit_blas_threads(1)
    after = {i['filepath']: i['num_threads'] for i in threadpool_info()
             if i['user_api'] == 'blas'}
    print(json.dumps({'before': before, 'limited': limited, 'after': after}))
""")


def test_limit_blas_threads_limits_every_loaded_blas_library():
    """Every BLAS library loaded (numpy's and scipy's OpenBLAS here) ends on one thread."""
    env = {k: v for k, v in os.environ.items()
           if k not in ('OPENBLAS_NUM_THREADS', 'OMP_NUM_THREADS', 'MKL_NUM_THREADS')}
    res = subprocess.run([sys.executable, '-c', _BLAS], capture_output=True, text=True,
                         timeout=120, env=env)
    assert res.returncode == 0, res.stderr
    out = json.loads(res.stdout.strip().splitlines()[-1])
    assert out['limited'], 'numpy and scipy load a BLAS library: it must be found'
    assert out['limited'] == sorted(out['before']), 'every loaded one, as sorted paths'
    assert all(n == 1 for n in out['after'].values()), out
    assert set(out['after']) == set(out['before'])
