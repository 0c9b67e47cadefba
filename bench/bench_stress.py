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
The wall-clock main job under CPU stress: 0, 1 and 2 busy-loop processes beside the stack.

Each run starts ``--load`` external busy-loop processes (plain ``python -c`` loops on
``time.monotonic()``, bounded in time, stopped by PID after the run), then the real stack as
``run_stack --wall-clock`` starts it (plant_sim, fat_controller, trajectory_generator,
path_input and mcap_recorder, each its own process, on wall-clock time, recording), in its
own ``ROS_DOMAIN_ID`` with localhost discovery, and a run_stack monitor: wait until the stack
is up, send the embedded default path, spin until the robot is at the goal (``--tolerance``)
and at rest (0.01 m/s for 0.5 s) or ``--timeout`` wall seconds have passed.

Measured per run: reached (at the goal and at rest), the final position error [mm], the safe
stops of the controller's supervisor (each ``stopping: <cause>`` on ``<ns>/control_mode``)
with their causes, the resumes (``resume``), plant blow-ups (a plant diagnostic at ERROR with
``simulation stopped``; also looked for in the plant's log), the achieved odom and
effort_cmd rates [Hz of the stack clock] and the run time (goal sent to the end). A run that
neither reaches the goal nor ends in a safe stop (``stopping``/``stopped`` the last mode) is
'diverged/other' - a process died, the robot limit-cycles, or the timeout hit while rolling.

Targets (issue 11, item 6): 0 load: 10/10 at the goal within 5 mm; 1 busy process: 10/10 at
the goal; 2 busy processes: every run at the goal or ended in a safe stop (no
'diverged/other'), and 0 blow-ups at every load. The script prints figures; it is not a
pass/fail test.

Usage::

    . scripts/env.sh
    python bench/bench_stress.py --runs 10
    python bench/bench_stress.py --runs 2 --loads 0,2 --keep /tmp/stress_logs
"""

import argparse
from dataclasses import dataclass, field
import os
from pathlib import Path
import statistics
import subprocess
import sys
import tempfile
import time

from ros_sphere_robot.tools.run_stack import DEFAULT_PATH, Monitor, Stack

NAMESPACE = 'robot1'
REST_SPEED_MPS = 0.01
HOLD_S = 0.5
READY_TIMEOUT_S = 120.0
ERROR = 2
#: One busy process: a bounded loop (it ends by itself should the bench itself be killed).
BUSY_CODE = ('import time\n'
             'end = time.monotonic() + {seconds:.1f}\n'
             'while time.monotonic() < end:\n'
             '    pass\n')
TARGETS = {0: 'target: 10/10 at the goal within 5 mm, 0 blow-ups',
           1: 'target: 10/10 at the goal, 0 blow-ups',
           2: 'target: every run at the goal or in a safe stop (0 diverged/other), 0 blow-ups'}


@dataclass
class RunResult:
    """What one run measured (errors in mm, rates in Hz of the stack clock, times in s)."""

    load: int
    reached: bool = False
    outcome: str = 'diverged/other'
    final_error_mm: float = float('nan')
    stops: list[str] = field(default_factory=list)
    resumes: int = 0
    blowups: list[str] = field(default_factory=list)
    odom_hz: float = float('nan')
    effort_hz: float = float('nan')
    run_s: float = float('nan')
    stopped_cleanly: bool = False
    note: str = ''
    log_tails: str = ''

    def line(self) -> str:
        """Return the printable per-run line."""
        causes = '; '.join(self.stops)
        out = (f'{self.outcome:15s} error {self.final_error_mm:8.1f} mm  '
               f'safe stops {len(self.stops)}{f" ({causes})" if causes else ""}  '
               f'resumes {self.resumes}  blow-ups {len(self.blowups)}  '
               f'odom {self.odom_hz:6.1f} Hz  effort_cmd {self.effort_hz:6.1f} Hz  '
               f'{self.run_s:5.1f} s')
        if not self.stopped_cleanly:
            out += '  NOT stopped cleanly'
        return out + (f'  [{self.note}]' if self.note else '')


def start_busy(n: int, seconds: float) -> list[subprocess.Popen]:
    """Start ``n`` busy-loop processes that end by themselves after ``seconds``."""
    code = BUSY_CODE.format(seconds=seconds)
    procs = []
    try:
        for _ in range(n):
            procs.append(subprocess.Popen([sys.executable, '-c', code],
                                          stdin=subprocess.DEVNULL, stdout=subprocess.DEVNULL,
                                          stderr=subprocess.DEVNULL))
    except BaseException:
        stop_busy(procs)
        raise
    return procs


def stop_busy(procs: list[subprocess.Popen]) -> None:
    """Kill the busy processes by PID and reap them."""
    for p in procs:
        if p.poll() is None:
            p.kill()
    for p in procs:
        p.wait(10.0)


def _level(status) -> int:
    level = status.level
    return level if isinstance(level, int) else int.from_bytes(level, 'little')


def blowups(monitor: Monitor, stack: Stack) -> list[str]:
    """Return the distinct plant blow-up messages (diagnostics, then the plant's log)."""
    found = sorted({st.message for st in monitor.diag_log
                    if 'plant' in st.name and _level(st) >= ERROR
                    and 'simulation stopped' in st.message})
    if not found:
        log = stack.log_dir / 'plant_sim.log'
        if log.is_file():
            found = [ln.strip() for ln in log.read_text(errors='replace').splitlines()
                     if 'simulation stopped' in ln][:1]
    return found


def one_run(load: int, timeout_s: float, tolerance_m: float, base: Path) -> RunResult:
    """Run the main job once beside ``load`` busy processes; always clean up."""
    from std_msgs.msg import String

    from ros_sphere_robot.adapters.qos import MODE_QOS

    result = RunResult(load)
    goal = DEFAULT_PATH[-1]
    busy: list[subprocess.Popen] = []
    stack = Stack(NAMESPACE, base / 'logs', record=True, bag_path=base / 'bag')
    monitor = None
    modes: list[str] = []
    since = None
    try:
        busy = start_busy(load, READY_TIMEOUT_S + timeout_s + 60.0)
        stack.start()
        monitor = Monitor(NAMESPACE, name='bench_stress_monitor')
        monitor.node.create_subscription(String, 'control_mode',
                                         lambda msg: modes.append(msg.data), MODE_QOS)
        if not monitor.wait_ready(1 + 1 + 1, READY_TIMEOUT_S, stack):
            result.note = f'the stack did not come up; dead: {stack.dead() or "none"}'
            return result
        since = time.monotonic()
        sends = monitor.deliver(lambda: monitor.send_path([list(p) for p in DEFAULT_PATH]))
        if sends != 1:
            result.note = ('path_input did not answer the goal' if not sends
                           else f'goal answered after {sends} sends')
        reached = monitor.spin_until(
            lambda: bool(stack.dead()) or (bool(monitor.plans) and monitor.at_goal(
                goal, tolerance_m, REST_SPEED_MPS, HOLD_S, since)),
            timeout_s)
        result.run_s = time.monotonic() - since
        dead = stack.dead()
        result.reached = reached and not dead
        if dead:
            result.note = (result.note + '; ' if result.note else '') + f'died: {dead}'
    finally:
        if monitor is not None:
            if since is not None:
                s = monitor.summary(goal, since)
                result.final_error_mm = s.final_error_m * 1e3
                result.odom_hz, result.effort_hz = s.odom_rate_hz, s.effort_rate_hz
            result.blowups = blowups(monitor, stack)
            monitor.close()
        result.stopped_cleanly = stack.stop()
        stop_busy(busy)
    result.stops = [m[len('stopping: '):] for m in modes if m.startswith('stopping: ')]
    result.resumes = sum(m == 'resume' for m in modes)
    if result.reached:
        result.outcome = 'reached'
    elif modes and modes[-1].startswith(('stopping: ', 'stopped: ')):
        result.outcome = 'safe stop'
    if result.outcome == 'diverged/other' or not result.stopped_cleanly:
        for exe in ('fat_controller', 'plant_sim', 'trajectory_generator'):
            tail = stack.log_tail(exe, 6)
            if tail:
                result.log_tails += f'\n    --- {exe} (last lines) ---\n' + '\n'.join(
                    '    ' + ln for ln in tail.splitlines())
    return result


def summarise(load: int, results: list[RunResult]) -> list[str]:
    """Return the summary row of one load and its target."""
    n = len(results)
    errors = [r.final_error_mm for r in results if r.final_error_mm == r.final_error_mm]
    med = statistics.median(errors) if errors else float('nan')
    worst = max(errors) if errors else float('nan')
    odom = [r.odom_hz for r in results if r.odom_hz == r.odom_hz]
    effort = [r.effort_hz for r in results if r.effort_hz == r.effort_hz]
    row = (f'{load:4d}  {sum(r.reached for r in results):3d}/{n:<3d}  {med:9.1f} {worst:9.1f}  '
           f'{sum(len(r.stops) for r in results):10d} {sum(r.resumes for r in results):7d}  '
           f'{sum(r.outcome == "safe stop" for r in results):9d}  '
           f'{sum(r.outcome == "diverged/other" for r in results):14d}  '
           f'{sum(len(r.blowups) for r in results):8d}  '
           f'{statistics.median(odom) if odom else float("nan"):7.1f} '
           f'{statistics.median(effort) if effort else float("nan"):7.1f}')
    return [row, f'      {TARGETS.get(load, "(no target for this load)")}: '
                 f'{"met" if target_met(load, results) else "NOT met"}']


def target_met(load: int, results: list[RunResult]) -> bool:
    """Return whether one load's results meet the issue's target."""
    if any(r.blowups for r in results):
        return False
    if load == 0:
        return all(r.reached and r.final_error_mm <= 5.0 for r in results)
    if load == 1:
        return all(r.reached for r in results)
    return not any(r.outcome == 'diverged/other' for r in results)


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.split('\n\n')[0])
    parser.add_argument('--runs', type=int, default=10, help='runs per load (10)')
    parser.add_argument('--loads', default='0,1,2',
                        help='numbers of busy processes, comma separated (0,1,2)')
    parser.add_argument('--timeout', type=float, default=60.0,
                        help='wall seconds from the goal to giving up, per run (60)')
    parser.add_argument('--tolerance', type=float, default=0.005,
                        help='position tolerance at the goal [m] (0.005)')
    parser.add_argument('--keep', default=None,
                        help="keep each run's logs and bag under this directory")
    args = parser.parse_args(argv)
    loads = [int(v) for v in args.loads.split(',') if v.strip()]
    os.environ['ROS_AUTOMATIC_DISCOVERY_RANGE'] = 'LOCALHOST'
    first_domain = os.getpid() % 100
    print(f'machine: {os.cpu_count()} cores, load average {os.getloadavg()[0]:.2f} at start; '
          f'{time.strftime("%Y-%m-%d %H:%M")}; wall clock, recording; goal '
          f'{DEFAULT_PATH[-1]} within {args.tolerance * 1e3:g} mm, timeout {args.timeout:g} s',
          flush=True)
    results: dict[int, list[RunResult]] = {}
    k = 0
    for load in loads:
        for run in range(args.runs):
            domain = (first_domain + k) % 100 + 1
            k += 1
            os.environ['ROS_DOMAIN_ID'] = str(domain)
            if args.keep:
                base = Path(args.keep).resolve() / f'load{load}_run{run + 1}'
                base.mkdir(parents=True, exist_ok=False)
                r = one_run(load, args.timeout, args.tolerance, base)
            else:
                with tempfile.TemporaryDirectory(prefix='bench_stress_') as tmp:
                    r = one_run(load, args.timeout, args.tolerance, Path(tmp))
            results.setdefault(load, []).append(r)
            print(f'load {load} run {run + 1:2d} (domain {domain:3d}): {r.line()}{r.log_tails}',
                  flush=True)
    print(f'\n{"load":>4s}  {"reached":7s}  {"err med":>9s} {"err max":>9s}  '
          f'{"safe stops":>10s} {"resumes":>7s}  {"safe stop":>9s}  {"diverged/other":>14s}  '
          f'{"blow-ups":>8s}  {"odom":>7s} {"effort":>7s}')
    print(f'{"":4s}  {"n/N":7s}  {"[mm]":>9s} {"[mm]":>9s}  {"(total)":>10s} {"(total)":>7s}  '
          f'{"(ended)":>9s}  {"(runs)":>14s}  {"(total)":>8s}  {"[Hz]":>7s} {"[Hz]":>7s}')
    for load in loads:
        for line in summarise(load, results[load]):
            print(line)
    return 0


if __name__ == '__main__':
    sys.exit(main())
