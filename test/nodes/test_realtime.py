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

"""Real-time scheduling of a loop node's process (nodes.realtime)."""

import os
import subprocess
import sys
import textwrap

import pytest

from ros_sphere_robot.nodes.realtime import request_fifo


class Recorder:
    """A scheduler stand-in: records the calls, refuses from a given thread on."""

    def __init__(self, refuse_tid=None, error=PermissionError):
        self.calls = []
        self.refuse_tid = refuse_tid
        self.error = error

    def __call__(self, tid, policy, priority):
        if tid == self.refuse_tid and policy == os.SCHED_FIFO:
            raise self.error(1, 'Operation not permitted')
        self.calls.append((tid, policy, priority))


def _tasks(tmp_path, tids):
    for tid in tids:
        (tmp_path / str(tid)).mkdir()
    return str(tmp_path)


def test_every_thread_gets_the_policy(tmp_path):
    setter = Recorder()
    outcome = request_fifo(50, task_dir=_tasks(tmp_path, [12, 7, 30]), setter=setter)
    assert outcome.applied and outcome.priority == 50 and outcome.threads == 3
    assert outcome.reason == ''
    assert setter.calls == [(7, os.SCHED_FIFO, 50), (12, os.SCHED_FIFO, 50),
                            (30, os.SCHED_FIFO, 50)]


def test_a_refusal_undoes_what_was_set_and_says_how_to_grant_it(tmp_path):
    setter = Recorder(refuse_tid=12)
    outcome = request_fifo(50, task_dir=_tasks(tmp_path, [7, 12, 30]), setter=setter)
    assert not outcome.applied and outcome.priority == 0 and outcome.threads == 0
    assert 'not permitted' in outcome.reason and 'rtprio' in outcome.reason
    # thread 7 was set, then put back; thread 30 never touched: never half real-time
    assert setter.calls == [(7, os.SCHED_FIFO, 50), (7, os.SCHED_OTHER, 0)]


def test_a_thread_that_ended_meanwhile_is_skipped(tmp_path):
    setter = Recorder(refuse_tid=12, error=ProcessLookupError)
    outcome = request_fifo(20, task_dir=_tasks(tmp_path, [7, 12]), setter=setter)
    assert outcome.applied and outcome.threads == 1


def test_zero_asks_for_nothing_and_out_of_range_is_refused(tmp_path):
    setter = Recorder()
    outcome = request_fifo(0, task_dir=_tasks(tmp_path, [1]), setter=setter)
    assert not outcome.applied and setter.calls == []
    for bad in (-1, 100):
        with pytest.raises(ValueError, match='0..99'):
            request_fifo(bad, setter=setter)


def test_a_missing_task_list_is_a_reason_not_an_exception(tmp_path):
    outcome = request_fifo(50, task_dir=str(tmp_path / 'absent'), setter=Recorder())
    assert not outcome.applied and 'cannot list the threads' in outcome.reason


def test_the_real_scheduler_in_a_child_process():
    """Every thread of a process (a second one included) ends under the policy, or none."""
    code = textwrap.dedent("""
        import os, threading
        from ros_sphere_robot.nodes.realtime import request_fifo
        go = threading.Event()
        worker = threading.Thread(target=go.wait)
        worker.start()
        out = request_fifo(10)
        policies = {os.sched_getscheduler(int(t)) for t in os.listdir('/proc/self/task')}
        go.set()
        worker.join()
        print(out.priority, out.threads, sorted(policies), repr(out.reason))
    """)
    done = subprocess.run([sys.executable, '-c', code], capture_output=True, text=True,
                          timeout=60, check=True)
    priority, threads, policies = done.stdout.split(' ', 3)[:3]
    if int(priority) == 10:
        assert int(threads) >= 2 and policies == f'[{os.SCHED_FIFO}]'
    else:          # a user without the right: nothing changed, and the reason says so
        assert int(threads) == 0 and policies == f'[{os.SCHED_OTHER}]'
        assert 'rtprio' in done.stdout
