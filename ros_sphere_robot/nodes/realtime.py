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
Real-time scheduling of a node's process: ``SCHED_FIFO`` for every thread, or why not.

A node in the 200 Hz loop on the wall clock (the plant, the controller) answers a state within
a fraction of a millisecond of work, but under the default time-sharing scheduler it waits
for whatever else is runnable on the machine's two cores: the p99 from a state's arrival to
the command was 1.1 ms with only a benchmark probe beside it, and busy processes make it
worse. A thread with a ``SCHED_FIFO`` priority runs as soon as its message arrives
(measured: 0.62 ms p99, docs/operation.md "Real-time scheduling"). ros2_control's
controller manager asks for the same (priority 50); like it, a process that may not gets one
clear message and runs on, time-shared.

Every thread of the process gets the policy (Linux schedules threads, not processes): the
middleware's receive threads, which hand a message to the executor, matter as much as the
executor's. Threads created later inherit it from their creator. The kernel's real-time
throttling (``/proc/sys/kernel/sched_rt_runtime_us``, 95 % by default) keeps a runaway
real-time thread from locking a core.

ROS-free: the node decides when it applies (on the wall clock only, see
:func:`nodes.runtime.request_realtime`); the ``realtime_priority`` parameter field is
``params.realtime.realtime_priority_param``.
"""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import dataclass
import os

from ros_sphere_robot.params.realtime import FIFO_PRIORITY_MAX, realtime_priority_param

__all__ = ['FIFO_PRIORITY_MAX', 'NOT_REQUESTED', 'SchedulingOutcome', 'realtime_priority_param',
           'request_fifo']

_HOW_TO = ('grant it with an rtprio limit (a line "<user> - rtprio 98" in '
           '/etc/security/limits.conf, then log in again), CAP_SYS_NICE, or start the node '
           'with chrt; 0 turns this off')


@dataclass(frozen=True)
class SchedulingOutcome:
    """
    What :func:`request_fifo` did.

    Attributes
    ----------
    priority : int
        The ``SCHED_FIFO`` priority now in force on every thread; 0: normal (time-shared)
        scheduling.
    threads : int
        Threads the policy was applied to.
    reason : str
        Why the policy is not in force ('' when it is).

    """

    priority: int
    threads: int
    reason: str

    @property
    def applied(self) -> bool:
        """Whether the process runs with a real-time priority."""
        return self.priority > 0


NOT_REQUESTED = SchedulingOutcome(0, 0, 'not requested')


def request_fifo(priority: int, task_dir: str = '/proc/self/task',
                 setter: Callable[[int, int, int], None] | None = None) -> SchedulingOutcome:
    """
    Put every thread of this process under ``SCHED_FIFO`` at ``priority``.

    All or nothing: when a thread refuses (no permission), the threads already changed go
    back to normal scheduling, so the process never runs half real-time.

    Parameters
    ----------
    priority : int
        1..99; 0 asks for nothing (normal scheduling).
    task_dir : str
        Where the thread ids are listed (``/proc/self/task`` on Linux).
    setter : callable, optional
        ``setter(tid, policy, priority)`` (default: ``os.sched_setscheduler``); for tests.

    Returns
    -------
    SchedulingOutcome
        The priority in force and, when it is not the one asked for, the reason.

    Raises
    ------
    ValueError
        ``priority`` outside 0..99.

    """
    if not 0 <= priority <= FIFO_PRIORITY_MAX:
        raise ValueError(f'priority must be in 0..{FIFO_PRIORITY_MAX}, got {priority}')
    if priority == 0:
        return SchedulingOutcome(0, 0, 'not requested (realtime_priority 0)')
    if not hasattr(os, 'SCHED_FIFO'):
        return SchedulingOutcome(0, 0, 'SCHED_FIFO is not available on this platform')
    if setter is None:
        def setter(tid: int, policy: int, prio: int) -> None:
            os.sched_setscheduler(tid, policy, os.sched_param(prio))
    try:
        tids = sorted(int(name) for name in os.listdir(task_dir))
    except OSError as exc:
        return SchedulingOutcome(0, 0, f'cannot list the threads ({exc})')
    changed: list[int] = []
    for tid in tids:
        try:
            setter(tid, os.SCHED_FIFO, priority)
        except ProcessLookupError:
            continue                    # the thread ended meanwhile
        except OSError as exc:
            for done in changed:
                try:
                    setter(done, os.SCHED_OTHER, 0)
                except OSError:
                    pass                # lowering is always allowed; a thread may have ended
            why = 'not permitted' if isinstance(exc, PermissionError) else str(exc)
            return SchedulingOutcome(0, 0, f'SCHED_FIFO priority {priority} {why}: {_HOW_TO}')
        changed.append(tid)
    return SchedulingOutcome(priority, len(changed), '')
