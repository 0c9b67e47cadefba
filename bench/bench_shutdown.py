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
Shutdown time of every executable of the stack: from the (first) signal to the process's exit.

Each round starts the whole stack as ``run_stack --wall-clock`` does (plant_sim,
fat_controller, trajectory_generator, path_input, mcap_recorder; installed configuration, the
stack's DDS transport, own namespace, localhost discovery), waits until every node has logged
its ready line and the controller controls, lets it run a moment, then stops every process
with the round's signal: SIGINT, SIGINT twice (the second 0.1 s later) or SIGTERM, in turn.
It prints each stop's time and exit code, and a table of the maxima and medians.

Target (issue 14): every node exits 0 within 2 s. The script prints figures; it is not a
pass/fail test (test/integration/test_shutdown.py asserts the exit code, the silence, the bag,
and a stop that waits on nothing).

Usage::

    . scripts/env.sh
    python bench/bench_shutdown.py --rounds 6
"""

import argparse
import os
import signal
import statistics
import sys
import tempfile
import time

from ros_sphere_robot.tools.run_stack import (config_path, executable_path, RECORDER,
                                              STACK_EXECUTABLES, WatchedProcess)

KINDS = ('SIGINT', 'SIGINT twice', 'SIGTERM')


class _Proc(WatchedProcess):
    def __init__(self, exe, ns, bag_dir):
        cmd = [str(executable_path(exe))]
        if exe == RECORDER:
            cmd += ['-d', bag_dir]
        cmd += ['--ros-args', '-r', f'__ns:={ns}']
        if config_path(exe).is_file():
            cmd += ['--params-file', str(config_path(exe))]
        super().__init__(cmd)


def _round(kind, index, bag_dir):
    ns = f'/bsd{os.getpid()}_{index}'
    procs = [_Proc(exe, ns, bag_dir) for exe in STACK_EXECUTABLES + (RECORDER,)]
    try:
        end = time.monotonic() + 300.0
        while not (all(p.logged(rf'\b{p.exe} ready\b') for p in procs)
                   and procs[1].logged('state received: controlling')):
            if any(p.popen.poll() is not None for p in procs) or time.monotonic() > end:
                raise RuntimeError('the stack did not come up: ' + ''.join(
                    f'\n--- {p.exe} ---\n' + '\n'.join(p.lines[-5:]) for p in procs))
            time.sleep(0.05)
        time.sleep(2.0)
        sig = signal.SIGTERM if kind == 'SIGTERM' else signal.SIGINT
        t0 = time.monotonic()
        for p in procs:
            p.popen.send_signal(sig)
        if kind == 'SIGINT twice':
            time.sleep(0.1)
            for p in procs:
                if p.popen.poll() is None:
                    p.popen.send_signal(signal.SIGINT)
        stops = {}
        while len(stops) < len(procs) and time.monotonic() - t0 < 60.0:
            for p in procs:
                if p.exe not in stops and p.popen.poll() is not None:
                    stops[p.exe] = (time.monotonic() - t0, p.popen.returncode)
            time.sleep(0.002)
        return stops
    finally:
        for p in procs:
            if p.popen.poll() is None:
                p.popen.kill()
                p.popen.wait()


def main(argv=None):
    parser = argparse.ArgumentParser(description=__doc__.split('\n\n')[0])
    parser.add_argument('--rounds', type=int, default=6,
                        help='stack starts; the signals SIGINT, SIGINT twice, SIGTERM in turn')
    args = parser.parse_args(argv)
    os.environ.setdefault('ROS_AUTOMATIC_DISCOVERY_RANGE', 'LOCALHOST')
    os.environ.setdefault('ROS_DOMAIN_ID', str(60 + os.getpid() % 40))
    times = {}
    with tempfile.TemporaryDirectory() as bag_dir:
        for i in range(args.rounds):
            kind = KINDS[i % len(KINDS)]
            stops = _round(kind, i, bag_dir)
            for exe, (s, rc) in sorted(stops.items()):
                print(f'round {i + 1} {kind:13s} {exe:22s} {s:.3f} s exit {rc}')
                times.setdefault(exe, []).append((s, rc))
    print(f'\n{"executable":22s} {"max [s]":>8s} {"median [s]":>10s}  exit codes   (load '
          f'{os.getloadavg()[0]:.1f})')
    for exe, got in times.items():
        secs = [s for s, _ in got]
        print(f'{exe:22s} {max(secs):8.3f} {statistics.median(secs):10.3f}  '
              f'{sorted({rc for _, rc in got})}')
    return 0


if __name__ == '__main__':
    sys.exit(main())
