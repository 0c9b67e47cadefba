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
run_stack.cli: the command line, and the main job ending at the plant's simulation failure.

Goal values that start with a minus sign are values; ``python -m`` runs the command; the
package re-exports the modules' public names. The main job is run with an initial state that
blows up within the first simulated second (the pendulum spinning at 100 rad/s at a
near-singular gimbal angle): it ends there with exit code 1 instead of waiting out its timeout.
"""

import os
import subprocess
import sys

import pytest

from ros_sphere_robot.tools import run_stack
from ros_sphere_robot.tools.run_stack import cli, monitor, supervisor
from ros_sphere_robot.tools.run_stack.cli import _attach_values, _parser
from ros_sphere_robot.tools.run_stack.supervisor import executable_path

NS = f'rs_fail_{os.getpid()}'


def test_negative_first_coordinates_are_values_as_written():
    args = _parser().parse_args(_attach_values(['--pose', '-0.3,0.2,0,0,0,1']))
    assert args.pose == (-0.3, 0.2, 0.0, 0.0, 0.0, 1.0)
    args = _parser().parse_args(_attach_values(['--path', '-1,0;-0.5,-.5', '--no-record']))
    assert args.path == [(-1.0, 0.0), (-0.5, -0.5)] and args.no_record
    args = _parser().parse_args(_attach_values(['--pose=-0.3,0,0,0,0,1', '--timeout', '5']))
    assert args.pose[0] == -0.3 and args.timeout == 5.0
    with pytest.raises(SystemExit):     # an option after --pose is still an option
        _parser().parse_args(_attach_values(['--pose', '--no-record']))


@pytest.mark.integration
def test_run_stack_ends_at_a_blow_up_with_exit_1_and_names_it(tmp_path):
    params = tmp_path / 'blow_up.yaml'
    params.write_text('/**/plant_sim:\n  ros__parameters:\n    initial:\n'
                      '      pendulum_hanging: false\n      q: [0.0, 1.5]\n'
                      '      q_dot: [0.0, 100.0]\n')
    proc = subprocess.run([str(executable_path('run_stack')), '--namespace', NS, '--no-record',
                           '--bag-dir', str(tmp_path), '--params-file', str(params),
                           '--timeout', '30'],
                          capture_output=True, text=True, timeout=500)
    out = proc.stdout
    print(out)
    assert proc.returncode == 1, out + proc.stderr
    failed = [ln for ln in out.splitlines() if "the plant's simulation failed" in ln]
    assert len(failed) == 1 and 'simulation failed at t =' in failed[0] and (
        'blow-up' in failed[0] or 'singularity' in failed[0]), (
        f'run_stack stops at the failure and names it, not at the timeout:\n{out}')
    assert 'did not come up' not in out and 'goal reached and at rest: yes' not in out


def test_python_m_runs_the_command():
    proc = subprocess.run([sys.executable, '-m', 'ros_sphere_robot.tools.run_stack', '--help'],
                          capture_output=True, text=True, timeout=120)
    assert proc.returncode == 0, proc.stdout + proc.stderr
    assert proc.stdout.startswith('usage: run_stack'), proc.stdout
    assert 'run_stack: the main job - start the whole stack' in proc.stdout
    assert 'The default path: (0, 0) -> (1, 0) -> (1.8, 0.6) -> (2.6, 0.6) [m].' in proc.stdout


def test_the_package_reexports_the_modules_public_names():
    for module in (supervisor, monitor, cli):
        for name in module.__all__:
            assert getattr(run_stack, name) is getattr(module, name), name
            assert name in run_stack.__all__, name
    assert run_stack.main is cli.main, 'the console script ros_sphere_robot.tools.run_stack:main'
