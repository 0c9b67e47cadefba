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
A visible start-up (issue 14): every executable logs exactly one ``<node> ready: ...`` line.

The real stack starts once (plant_sim, fat_controller, trajectory_generator, path_input and
mcap_recorder, each its own process, as ``run_stack`` starts them: lockstep on simulated time),
then ``mcap_player`` plays the bag the recorder wrote. A node logs its ready line at the end of
its constructor, before its executor runs: the test waits until each node has done what it
does only once it runs (plant, controller, path_input and trajectory_generator a diagnostic
status, the controller its first controlled state; the recorder its first recorded topic,
which it looks for after its ready line) and then requires in each log one ready line, from
the node's own (namespaced) logger, after the first-start line if the kernels were compiled,
and before that work where the log shows it:
the controller is ready before it controls ("state received: controlling"), the plant before
the controller controls (on the plant's state, which the plant publishes only once built),
the recorder before it records a topic. path_input and trajectory_generator are not ordered
against the controller: independent processes (they subscribe before they load their kernels,
so even ``Monitor.wait_ready`` can return before their line). Only orders that follow from
causality are asserted, never times, so the test holds on a loaded machine (waits are capped
at ``WALL_CAP_S``, which only a stack that stopped altogether reaches).
"""

import os
import re
import subprocess

import pytest

from ros_sphere_robot.tools.run_stack import (executable_path, Monitor, Stack,
                                              stack_environment)

pytestmark = pytest.mark.integration
NS = f'it_startup_{os.getpid()}'
WALL_CAP_S = 900.0
#: ``[INFO] [<stamp s>] [<logger>]: <message>``: rclpy's default console format.
_LINE = re.compile(r'^\[\w+\] \[(\d+\.\d+)\] \[([^\]]*)\]: (.*)$')
FIRST_START = 'first start: compiling'
CONTROLLING = 'state received: controlling'
#: The nodes that publish a diagnostic status (on a timer: only once they run).
STATUS_NODES = ('plant_sim', 'fat_controller', 'trajectory_generator', 'path_input')


def _events(path):
    """Return ``(stamp [s], logger, message)`` of every log line of one process."""
    if not path.is_file():
        return []
    return [(float(m.group(1)), m.group(2), m.group(3))
            for m in map(_LINE.match, path.read_text(errors='replace').splitlines()) if m]


def _index(events, prefix):
    """Return the index of the first message starting with ``prefix``, or None."""
    return next((i for i, (_, _, msg) in enumerate(events) if msg.startswith(prefix)), None)


def _check_ready_line(events, exe, text):
    """Assert one ready line, by the node's logger, after any first-start line; return it."""
    ready = [i for i, (_, _, msg) in enumerate(events) if msg.startswith(f'{exe} ready: ')]
    assert len(ready) == 1, f'{exe} logged {len(ready)} ready lines (one wanted):\n{text}'
    _, logger, _ = events[ready[0]]
    assert logger.rsplit('.', 1)[-1] == exe, f"the ready line is not the node's: {logger}"
    first = [i for i, (_, _, msg) in enumerate(events) if msg.startswith(FIRST_START)]
    assert len(first) <= 1, f'{exe}: the first-start line is logged once at most:\n{text}'
    assert all(i < ready[0] for i in first), \
        f'{exe}: the kernels compile while the node is built, before it is ready:\n{text}'
    return ready[0]


def test_every_executable_logs_one_ready_line_before_it_serves(tmp_path):
    stack = Stack(NS, tmp_path / 'logs', record=True, bag_path=tmp_path / 'bag',
                  real_time_factor=1.0, lockstep=True)
    monitor = None

    def logs():
        return {exe: _events(stack.log_dir / f'{exe}.log') for exe in stack.executables}

    def serving():
        # What each node does only after its ready line: a diagnostic status (a timer: once
        # the node spins), a state controlled on, the recorder's first recorded topic.
        published = {st.name.split(':')[0] for st in monitor.diag_log}
        ev = logs()
        return (all(f'/{NS}/{exe}' in published for exe in STATUS_NODES)
                and _index(ev['mcap_recorder'], 'recording /') is not None
                and _index(ev['fat_controller'], CONTROLLING) is not None)
    try:
        stack.start()
        monitor = Monitor(NS, name='startup_monitor')
        assert monitor.wait_ready(3, WALL_CAP_S, stack), \
            f'the stack did not come up: {stack.dead()}' + stack.log_tails(25)
        assert monitor.spin_until(lambda: serving() or bool(stack.dead()), WALL_CAP_S) \
            and not stack.dead(), 'a node never began its work' + stack.log_tails(25)
    finally:
        if monitor is not None:
            monitor.close()
        stack.stop()
    ev = logs()
    assert set(ev) == {'plant_sim', 'fat_controller', 'trajectory_generator', 'path_input',
                       'mcap_recorder'}
    ready = {exe: _check_ready_line(e, exe, stack.log_tail(exe, 40)) for exe, e in ev.items()}

    ctrl = ev['fat_controller']
    controlling = _index(ctrl, CONTROLLING)
    assert ready['fat_controller'] < controlling, \
        'the controller controls only once it is ready:\n' + stack.log_tail('fat_controller')
    assert ev['plant_sim'][ready['plant_sim']][0] <= ctrl[controlling][0], (
        'the controller controlled before the plant, whose state it uses, was ready:\n'
        + stack.log_tail('plant_sim') + '\n' + stack.log_tail('fat_controller'))
    rec = ev['mcap_recorder']
    first_topic = _index(rec, 'recording /')
    assert first_topic is not None and ready['mcap_recorder'] < first_topic, \
        'the recorder records once it is ready:\n' + stack.log_tail('mcap_recorder')

    # The player (not part of the stack) plays the bag just written, fast, elsewhere.
    played = subprocess.run(
        [str(executable_path('mcap_player')), str(stack.bag_path), '--rate', '20',
         '--delay', '0', '--topics', f'/{NS}/*', '--remap', f'/{NS}', f'/{NS}_replay'],
        stdout=subprocess.PIPE, stderr=subprocess.STDOUT, stdin=subprocess.DEVNULL,
        text=True, env=stack_environment(), timeout=WALL_CAP_S)
    assert played.returncode == 0, played.stdout
    log = tmp_path / 'mcap_player.log'
    log.write_text(played.stdout)
    _check_ready_line(_events(log), 'mcap_player', played.stdout)
