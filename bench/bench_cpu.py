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
CPU of every process of the whole stack on wall-clock time: idle, then rolling.

Starts the real stack as ``run_stack --wall-clock`` does (plant_sim, fat_controller,
trajectory_generator, path_input and mcap_recorder, each its own process, own
``ROS_DOMAIN_ID``, localhost discovery), waits until it is up, then measures each process's
CPU time (user + system from ``/proc/<pid>/stat``, in % of one core) over ``--idle`` seconds
with no goal and nothing else subscribed (the readiness monitor is closed first: a 200 Hz
subscriber of its own would load the publishers), then starts a monitor, sends the embedded
default path and measures again while the robot rolls (from the goal to the robot at rest at
the goal). The monitor is reported on its own line and not counted in the stack's total; its
subscriptions to odom and effort_cmd do load their publishers during the rolling phase.

Budget (issue 11): idle stack <= 50 % of one core, rolling <= 70 %. The script prints
figures; it is not a pass/fail test.

Usage::

    . scripts/env.sh
    python bench/bench_cpu.py                    # 20 s idle, then the default path
    python bench/bench_cpu.py --idle 60 --runs 3
"""

import argparse
import os
from pathlib import Path
import sys
import tempfile
import time

from ros_sphere_robot.tools.run_stack import DEFAULT_PATH, Monitor, Stack

_TICK = os.sysconf('SC_CLK_TCK')


def cpu_seconds(pid: int) -> float:
    """Return the user + system CPU time of a process [s] (0 when it has gone)."""
    try:
        fields = Path(f'/proc/{pid}/stat').read_text().rsplit(')', 1)[1].split()
    except OSError:
        return 0.0
    return (int(fields[11]) + int(fields[12])) / _TICK


def snapshot(stack: Stack) -> dict[str, float]:
    """Return the CPU seconds of every process of the stack and of this one."""
    out = {exe: cpu_seconds(p.pid) for exe, p in stack.procs.items()}
    out['(monitor)'] = time.process_time()
    return out


def usage(before: dict[str, float], after: dict[str, float], wall_s: float) -> dict[str, float]:
    """Return % of one core per process between two snapshots."""
    return {k: 100.0 * (after[k] - before[k]) / wall_s for k in before}


def one_run(idle_s: float, timeout_s: float, base: Path) -> tuple[dict, dict, str]:
    stack = Stack('bench_cpu', base / 'logs', record=True, bag_path=base / 'bag')
    monitor = None
    try:
        stack.start()
        monitor = Monitor('bench_cpu', name='bench_cpu_monitor')
        if not monitor.wait_ready(3, 180.0, stack):
            raise SystemExit(f'the stack did not come up: {stack.dead()}')
        monitor.close()
        monitor = None
        time.sleep(3.0)                             # let start-up transients pass
        t0, c0 = time.monotonic(), snapshot(stack)
        time.sleep(idle_s)
        idle = usage(c0, snapshot(stack), time.monotonic() - t0)
        monitor = Monitor('bench_cpu', name='bench_cpu_monitor')
        if not monitor.wait_ready(3, 60.0, stack):
            raise SystemExit(f'the stack went down: {stack.dead()}')
        since = time.monotonic()
        monitor.deliver(lambda: monitor.send_path([list(p) for p in DEFAULT_PATH]))
        t0, c0 = time.monotonic(), snapshot(stack)
        goal = DEFAULT_PATH[-1]
        reached = monitor.spin_until(
            lambda: bool(stack.dead()) or (bool(monitor.plans) and monitor.at_goal(
                goal, 0.005, 0.01, 0.5, since)), timeout_s)
        rolling = usage(c0, snapshot(stack), time.monotonic() - t0)
        s = monitor.summary(goal, since)
        note = (f'{"reached" if reached else "NOT reached"}, final error '
                f'{s.final_error_m * 1e3:.1f} mm, {s.duration_s:.1f} s, odom {s.odom_rate_hz:.1f} '
                f'Hz, effort_cmd {s.effort_rate_hz:.1f} Hz')
        return idle, rolling, note
    finally:
        if monitor is not None:
            monitor.close()
        stack.stop()


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.split('\n\n')[0])
    parser.add_argument('--idle', type=float, default=20.0, help='idle window [s]')
    parser.add_argument('--timeout', type=float, default=60.0, help='rolling timeout [s]')
    parser.add_argument('--runs', type=int, default=1)
    args = parser.parse_args(argv)
    os.environ.setdefault('ROS_DOMAIN_ID', str(40 + os.getpid() % 50))
    os.environ.setdefault('ROS_AUTOMATIC_DISCOVERY_RANGE', 'LOCALHOST')
    print(f'machine: {os.cpu_count()} cores, load average {os.getloadavg()[0]:.2f} at start; '
          f'{time.strftime("%Y-%m-%d %H:%M")}')
    for run in range(args.runs):
        with tempfile.TemporaryDirectory(prefix='bench_cpu_') as tmp:
            idle, rolling, note = one_run(args.idle, args.timeout, Path(tmp))
        print(f'run {run + 1}: {note}')
        print(f'  {"process":24s} {"idle %":>8s} {"rolling %":>10s}')
        for name in idle:
            print(f'  {name:24s} {idle[name]:8.1f} {rolling[name]:10.1f}')
        stack_idle = sum(v for k, v in idle.items() if k != '(monitor)')
        stack_roll = sum(v for k, v in rolling.items() if k != '(monitor)')
        print(f'  {"stack total":24s} {stack_idle:8.1f} {stack_roll:10.1f}   '
              '[budget: idle <= 50 %, rolling <= 70 % of one core]')
    return 0


if __name__ == '__main__':
    sys.exit(main())
