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
Start-up time of the whole stack: from starting its processes to "controlling", per node.

Starts the real stack as ``run_stack --wall-clock`` does (plant_sim, fat_controller,
trajectory_generator, path_input and mcap_recorder, each its own process, run_stack's default
DDS transport, own ``ROS_DOMAIN_ID``, localhost discovery) and measures, in wall time from
the instant just before the first process is started (the readiness monitor is created
before, so its own start-up is not counted):

* **controlling**: until ``Monitor.wait_ready`` returns, the moment ``run_stack`` sends its
  goal: odometry flows, the controller answers the states with ``effort_cmd`` (the loop is
  closed), path_input subscribes to ``goal_path`` / ``goal_pose``, trajectory_generator to
  ``contact_path``, and the recorder to ``odom``;
* per node, until its ``<node> ready: ...`` log line (the stamp rclpy's logger gives the line,
  on the system clock); and the controller's ``state received: controlling`` line (its
  first state used). "all ready" is the last ready line: path_input and
  trajectory_generator subscribe before they load their kernels, so ``wait_ready`` can
  return before they are ready.

``--first`` gives the stack's processes an empty temporary ``NUMBA_CACHE_DIR`` (a fresh one
each run): a first start after install, every kernel compiles, and each node logs the
first-start line (``first start: compiling ...``). The default uses the user's cache
(``core.kernel_cache``); if it holds no kernels yet, one unmeasured start fills it first.
Each run also counts the files the run wrote into the cache (0 for a warm start: nothing was
compiled) and any ``.nbi`` / ``.nbc`` written under the package's source tree (always 0).

Target (issue 14): <= 10 s from launch to controlling after the first start. The script
prints figures; it is not a pass/fail test.

Usage::

    . scripts/env.sh
    python bench/bench_startup.py --first --runs 1     # a first start after install
    python bench/bench_startup.py --runs 3             # later starts (warm cache)
"""

import argparse
import math
import os
from pathlib import Path
import re
import statistics
import sys
import tempfile
import time

import ros_sphere_robot
from ros_sphere_robot.core.kernel_cache import cache_dir, kernels_cached
from ros_sphere_robot.tools.run_stack import Monitor, RECORDER, Stack, STACK_EXECUTABLES

NODES = STACK_EXECUTABLES + (RECORDER,)
#: ``[INFO] [<stamp s>] [<logger>]: <message>``: rclpy's default console format.
_LINE = re.compile(r'^\[\w+\] \[(\d+\.\d+)\] \[[^\]]*\]: (.*)$')
FIRST_START = 'first start: compiling'
CONTROLLING = 'state received: controlling'


def log_events(path: Path) -> list[tuple[float, str]]:
    """Return ``(stamp [s, system clock], message)`` of every log line of one process."""
    if not path.is_file():
        return []
    out = []
    for line in path.read_text(errors='replace').splitlines():
        m = _LINE.match(line)
        if m:
            out.append((float(m.group(1)), m.group(2)))
    return out


def first_stamp(events: list[tuple[float, str]], prefix: str) -> float | None:
    """Return the stamp of the first message that starts with ``prefix``, or None."""
    return next((t for t, msg in events if msg.startswith(prefix)), None)


def files_since(root: Path, since: float, pattern: str = '*') -> int:
    """Return how many files matching ``pattern`` under ``root`` changed after ``since``."""
    if not root.is_dir():
        return 0
    return sum(1 for p in root.rglob(pattern) if p.is_file() and p.stat().st_mtime >= since)


def one_start(base: Path, ns: str, timeout_s: float) -> dict[str, float | int | str]:
    """Start the stack once; return its figures [s after launch] (nan: never came)."""
    stack = Stack(ns, base / 'logs', record=True, bag_path=base / 'bag')
    monitor = Monitor(ns, name='bench_startup_monitor')
    source = Path(ros_sphere_robot.__file__).resolve().parent
    fig: dict[str, float | int | str] = {}
    try:
        t0_wall, t0 = time.time(), time.monotonic()
        stack.start()
        up = monitor.wait_ready(3, timeout_s, stack)
        fig['controlling'] = time.monotonic() - t0 if up else float('nan')
        if not up:
            fig['note'] = f'the stack did not come up (dead: {stack.dead() or "none"})'
            print(stack.log_tails(), file=sys.stderr)

        def events() -> dict[str, list[tuple[float, str]]]:
            return {exe: log_events(stack.log_dir / f'{exe}.log') for exe in NODES}

        def all_ready() -> bool:
            return all(first_stamp(ev, f'{exe} ready') is not None
                       for exe, ev in events().items()) or bool(stack.dead())
        if up:
            monitor.spin_until(all_ready, timeout_s)
        ev = events()
        for exe in NODES:
            t = first_stamp(ev[exe], f'{exe} ready')
            fig[exe] = t - t0_wall if t is not None else float('nan')
        t = first_stamp(ev['fat_controller'], CONTROLLING)
        fig['controller log: controlling'] = t - t0_wall if t is not None else float('nan')
        ready = [float(fig[exe]) for exe in NODES]
        fig['all ready'] = float('nan') if any(map(math.isnan, ready)) else max(ready)
        fig['first-start lines'] = sum(first_stamp(ev[exe], FIRST_START) is not None
                                       for exe in NODES)
        fig['cache files written'] = files_since(cache_dir(), t0_wall)
        fig['.nb* under the sources'] = (files_since(source, t0_wall, '*.nbi')
                                         + files_since(source, t0_wall, '*.nbc'))
    finally:
        monitor.close()
        stack.stop()
    return fig


COLUMNS = ('controlling', 'all ready', *NODES, 'controller log: controlling')
COUNTS = ('first-start lines', 'cache files written', '.nb* under the sources')


def _report(runs: list[dict[str, float | int | str]], first: bool) -> None:
    kind = 'first start (empty NUMBA_CACHE_DIR)' if first else 'later starts (warm cache)'
    print(f'\n== {kind}: seconds from launch (wall clock) ==')
    header = ['run'] + [c.replace('controller log: ', 'ctrl log ') for c in COLUMNS]
    widths = [max(6, len(h)) for h in header]
    print('  '.join(h.rjust(w) for h, w in zip(header, widths)))
    for i, fig in enumerate(runs, 1):
        cells = [str(i)] + [f'{fig[c]:.2f}' for c in COLUMNS]
        print('  '.join(c.rjust(w) for c, w in zip(cells, widths)))
    if len(runs) > 1:
        for name, fn in (('median', statistics.median), ('max', max)):
            cells = [name] + [f'{fn([float(f[c]) for f in runs]):.2f}' for c in COLUMNS]
            print('  '.join(c.rjust(w) for c, w in zip(cells, widths)))
    for i, fig in enumerate(runs, 1):
        counts = ', '.join(f'{c} {fig[c]}' for c in COUNTS)
        print(f'run {i}: {counts}' + (f'; {fig["note"]}' if 'note' in fig else ''))
    print('target (issue 14): controlling <= 10 s after the first start')


def main(argv: list[str] | None = None) -> int:
    """Run the benchmark and print its figures."""
    parser = argparse.ArgumentParser(description=__doc__.split('\n\n')[0].strip())
    parser.add_argument('--first', action='store_true',
                        help='each run with an empty temporary NUMBA_CACHE_DIR (everything '
                             'compiles: a first start after install)')
    parser.add_argument('--runs', type=int, default=3, help='starts measured (3)')
    parser.add_argument('--timeout', type=float, default=600.0,
                        help='longest wait for the stack and for each ready line [s] (600: '
                             'a first start compiles for minutes on a loaded machine)')
    args = parser.parse_args(argv)
    os.environ.setdefault('ROS_DOMAIN_ID', str(1 + (os.getpid() + 20) % 100))
    os.environ.setdefault('ROS_AUTOMATIC_DISCOVERY_RANGE', 'LOCALHOST')
    print(f'machine: {os.cpu_count()} cores, load average '
          f'{" / ".join(f"{v:.2f}" for v in os.getloadavg())} at start; '
          f'{time.strftime("%Y-%m-%d %H:%M %Z")}')
    runs = []
    with tempfile.TemporaryDirectory(prefix='bench_startup_') as tmp:
        if not args.first and not kernels_cached():
            print(f'the kernel cache {cache_dir()} is cold: one unmeasured start fills it')
            one_start(Path(tmp) / 'warmup', f'bench_startup_{os.getpid()}_w', args.timeout)
        for i in range(args.runs):
            if args.first:
                os.environ['NUMBA_CACHE_DIR'] = tempfile.mkdtemp(prefix='numba_', dir=tmp)
            runs.append(one_start(Path(tmp) / f'run{i}', f'bench_startup_{os.getpid()}_{i}',
                                  args.timeout))
            print(f'run {i + 1}: controlling after {runs[-1]["controlling"]:.2f} s, all ready '
                  f'after {runs[-1]["all ready"]:.2f} s (load average '
                  f'{os.getloadavg()[0]:.2f})', flush=True)
    _report(runs, args.first)
    return 0


if __name__ == '__main__':
    sys.exit(main())
