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
run_stack.supervisor: the stack's processes, their command lines, environment and stop order.

The command lines are checked as built (nothing is started); the stop order on stand-ins for
the processes; :class:`WatchedProcess` on a small Python process that logs a line and exits 0
on SIGTERM.
"""

import signal
import sys
import time

from ros_sphere_robot.tools.run_stack.dds import dds_overrides
from ros_sphere_robot.tools.run_stack.supervisor import (config_path, executable_path, RECORDER,
                                                         Stack, stack_environment,
                                                         STACK_EXECUTABLES, WatchedProcess)


def test_the_stack_environment_is_the_callers_with_the_dds_overrides():
    env = stack_environment({'PATH': '/bin'})
    assert env == {'PATH': '/bin', **dds_overrides({})}
    local = {'PATH': '/bin', 'ROS_AUTOMATIC_DISCOVERY_RANGE': 'LOCALHOST'}
    assert stack_environment(local) == {**local, **dds_overrides(local)}
    assert stack_environment(local)['ROS_AUTOMATIC_DISCOVERY_RANGE'] == 'SYSTEM_DEFAULT'
    assert stack_environment({'FASTDDS_BUILTIN_TRANSPORTS': 'SHM'}) == {
        'FASTDDS_BUILTIN_TRANSPORTS': 'SHM'}, 'a choice of the environment is kept'


def test_command_lines_namespace_configure_and_clock_each_executable(tmp_path):
    wall = Stack('/robot3/', tmp_path, bag_path=tmp_path / 'b', params_files=[tmp_path / 'x.yaml'],
                 node_args={'plant_sim': ['-p', 'x:=1.0']})
    assert wall.namespace == '/robot3' and wall.executables == [*STACK_EXECUTABLES, RECORDER]
    plant = wall.command('plant_sim')
    assert plant[:4] == [str(executable_path('plant_sim')), '--ros-args', '-r', '__ns:=/robot3']
    assert plant[4:8] == ['--params-file', str(config_path('plant_sim')),
                          '--params-file', str(tmp_path / 'x.yaml')]
    assert plant[8:] == ['-p', 'x:=1.0'], 'wall clock: no clock options'
    assert wall.command(RECORDER)[-2:] == ['-p', f'bag_name:={tmp_path / "b"}']
    assert not wall.lockstep, 'lockstep needs simulated time'
    sim = Stack('robot3', tmp_path, record=False, real_time_factor=2.0, lockstep=True)
    assert sim.executables == list(STACK_EXECUTABLES) and sim.lockstep
    assert sim.command('plant_sim')[-8:] == [
        '-r', '/clock:=/robot3/clock', '-p', 'publish_clock:=true', '-p', 'real_time_factor:=2.0',
        '-p', 'lockstep:=true']
    assert sim.command('fat_controller')[-6:] == [
        '-r', '/clock:=/robot3/clock', '-p', 'use_sim_time:=true',
        '-p', 'trigger_on_state:=true']
    assert sim.command('path_input')[-4:] == ['-r', '/clock:=/robot3/clock',
                                              '-p', 'use_sim_time:=true']


class _StandIn:
    """A process that exits 0 on its first signal, noting the order of the stops."""

    def __init__(self, exe, stopped):
        self.exe, self.stopped, self.returncode = exe, stopped, None

    def poll(self):
        return self.returncode

    def send_signal(self, sig):
        assert sig == signal.SIGINT
        self.stopped.append(self.exe)
        self.returncode = 0

    def wait(self, timeout):
        return self.returncode


def test_stop_sends_sigint_in_reverse_start_order_the_recorder_last(tmp_path):
    stack = Stack('robot3', tmp_path)
    stopped = []
    stack.procs = {exe: _StandIn(exe, stopped) for exe in stack.executables}
    assert stack.stop() is True
    assert stopped == [*reversed(STACK_EXECUTABLES), RECORDER]
    assert stack.return_codes == dict.fromkeys(stack.executables, 0)
    assert stack.stop() is True and len(stopped) == len(stack.executables), 'stopped once'


def test_watched_process_reads_its_output_and_times_a_stop():
    code = ('import signal, sys, time\n'
            'signal.signal(signal.SIGTERM, lambda *_: sys.exit(0))\n'
            'print("first line")\n'
            'print("watched ready", flush=True)\n'
            'time.sleep(60)\n')
    proc = WatchedProcess([sys.executable, '-c', code])
    try:
        assert proc.exe == sys.executable.rsplit('/', 1)[-1]
        assert proc.signalled_at is None and not proc.poll()
        assert not proc.wait_exit(0.01), 'still running'
        end = time.monotonic() + 60.0
        while not proc.logged(r'\bready$') and time.monotonic() < end:
            time.sleep(0.01)
        assert proc.lines == ['first line', 'watched ready'], 'lines without their newlines'
        proc.signal(signal.SIGTERM)
        assert proc.wait_exit(30.0) and proc.popen.returncode == 0
        assert 0.0 <= proc.stop_s < 30.0
        assert proc.output() == 'first line\nwatched ready'
    finally:
        proc.kill()


def test_watched_process_kill_ends_a_process_that_ignores_signals():
    code = 'import signal, time\nsignal.signal(signal.SIGINT, signal.SIG_IGN)\ntime.sleep(60)\n'
    proc = WatchedProcess([sys.executable, '-c', code], env={'PATH': '/usr/bin:/bin'})
    proc.kill()
    assert proc.poll() and proc.popen.returncode == -signal.SIGKILL
    assert proc.signalled_at is None and proc.exited_at is not None, 'a kill is no signal'


def test_a_restarted_process_logs_to_a_file_of_its_own_and_the_tails_show_both(tmp_path,
                                                                               monkeypatch):
    runs = iter(['first run', 'second run'])

    def command(self, exe):
        return [sys.executable, '-c', f'print("{exe}: {next(runs)}")']
    monkeypatch.setattr(Stack, 'command', command)
    stack = Stack('robot3', tmp_path, record=False, executables=('path_input',))
    stack.start()
    assert stack.procs['path_input'].wait(30.0) == 0
    path = stack.restart('path_input')
    assert stack.procs['path_input'].wait(30.0) == 0
    assert path == tmp_path / 'path_input.1.log'
    assert stack.log_paths['path_input'] == [tmp_path / 'path_input.log', path]
    assert stack.log_tail('path_input') == ('path_input: first run\n'
                                            '(restarted: path_input.1.log)\n'
                                            'path_input: second run')
    assert stack.log_tails() == '\n--- path_input ---\n' + stack.log_tail('path_input')
