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
Two robots on one machine at once: two wall-clock stacks in two namespaces, one ROS domain.

Starts two stacks as ``run_stack --wall-clock`` does (plant_sim, fat_controller,
trajectory_generator and path_input, each its own process; no recorder unless ``--record``,
to keep the CPU in budget) in the namespaces ``robot1`` and ``robot2`` of one
``ROS_DOMAIN_ID`` (localhost discovery; the namespaces keep them apart), with two run_stack
monitors spun by one executor. robot1 gets the embedded default path, robot2 a different
path of similar length (``--path2``); both are sent at once and the bench spins until each
robot is at its goal (``--tolerance``) and at rest (0.01 m/s for 0.5 s), or ``--timeout``.

Measured per robot: reached, final position error [mm], the safe stops of its supervisor
(``stopping: <cause>`` on ``<ns>/control_mode``) and resumes, plant blow-ups (a plant
diagnostic at ERROR with ``simulation stopped``), the achieved odom and effort_cmd rates [Hz];
and the CPU (user + system, % of one core, ``cpu_seconds`` of ``bench_cpu.py``) of every
process of both stacks and of this monitor while the robots roll (goal sent to the end).

What to look for (issue 11, item 7, which sets no figures of its own): both robots at their
goals, each run ending at the goal or in a safe stop, 0 blow-ups, odom and effort_cmd near
200 Hz, and both stacks together within the machine (2 cores = 200 % of one core). The script
prints figures; it is not a pass/fail test.

Usage::

    . scripts/env.sh
    python bench/bench_two_robots.py --runs 3
    python bench/bench_two_robots.py --runs 1 --record
"""

import argparse
import os
from pathlib import Path
import sys
import tempfile
import time

from ros_sphere_robot.tools.run_stack import DEFAULT_PATH, Monitor, Stack

sys.path.insert(0, str(Path(__file__).resolve().parent))
from bench_cpu import cpu_seconds  # noqa: E402, I100  (the sibling benchmark's helper)

ROBOTS = ('robot1', 'robot2')
#: robot2's default goal path [m]: 1.8 m with a right-angle corner (robot1: the default path).
PATH2 = ((0.0, 0.0), (1.0, 0.0), (1.0, -0.8))
REST_SPEED_MPS = 0.01
HOLD_S = 0.5
READY_TIMEOUT_S = 120.0
ERROR = 2


def _parse_points(text: str) -> list[tuple[float, float]]:
    points = [tuple(float(v) for v in p.split(',')) for p in text.split(';') if p.strip()]
    if len(points) < 2 or any(len(p) != 2 for p in points):
        raise argparse.ArgumentTypeError('a path is "x,y;x,y;..." (two numbers a pose)')
    return points  # type: ignore[return-value]


def _level(status) -> int:
    level = status.level
    return level if isinstance(level, int) else int.from_bytes(level, 'little')


def snapshot(stacks: list[Stack]) -> dict[str, float]:
    """Return the CPU seconds of every process of the stacks and of this one."""
    out = {f'{s.namespace.strip("/")}/{exe}': cpu_seconds(p.pid)
           for s in stacks for exe, p in s.procs.items()}
    out['(monitor)'] = time.process_time()
    return out


def one_run(paths: dict[str, list], timeout_s: float, tolerance_m: float, record: bool,
            base: Path) -> tuple[dict[str, str], dict[str, float], bool]:
    """Roll both robots once; return per-robot lines, CPU % per process, clean stop."""
    from std_msgs.msg import String

    from ros_sphere_robot.adapters.qos import MODE_QOS

    stacks = [Stack(ns, base / ns / 'logs', record=record, bag_path=base / ns / 'bag')
              for ns in ROBOTS]
    monitors: dict[str, Monitor] = {}
    modes: dict[str, list[str]] = {ns: [] for ns in ROBOTS}
    lines: dict[str, str] = {}
    cpu: dict[str, float] = {}
    try:
        for s in stacks:
            s.start()
        first = None
        for ns in ROBOTS:
            m = Monitor(ns, name=f'bench_two_{ns}', share=first)
            first = first or m
            monitors[ns] = m
            m.node.create_subscription(String, 'control_mode',
                                       lambda msg, ns=ns: modes[ns].append(msg.data), MODE_QOS)
        for s, ns in zip(stacks, ROBOTS):
            if not monitors[ns].wait_ready(2 + int(record), READY_TIMEOUT_S, s):
                lines[ns] = f'the stack did not come up; dead: {s.dead() or "none"}'
                return lines, cpu, False
        t0, c0 = time.monotonic(), snapshot(stacks)
        since = {}
        for ns in ROBOTS:
            m = monitors[ns]
            since[ns] = time.monotonic()
            sends = m.deliver(lambda m=m, ns=ns: m.send_path(paths[ns]))
            if sends != 1:
                lines[ns] = ('path_input did not answer the goal; ' if not sends
                             else f'goal answered after {sends} sends; ')
        done = dict.fromkeys(ROBOTS, False)

        def all_there() -> bool:
            for ns in ROBOTS:
                m = monitors[ns]
                done[ns] = done[ns] or (bool(m.plans) and m.at_goal(
                    paths[ns][-1], tolerance_m, REST_SPEED_MPS, HOLD_S, since[ns]))
            return all(done.values()) or any(s.dead() for s in stacks)

        first.spin_until(all_there, timeout_s)
        wall = time.monotonic() - t0
        c1 = snapshot(stacks)
        cpu = {k: 100.0 * (c1[k] - c0[k]) / wall for k in c0}
        for s, ns in zip(stacks, ROBOTS):
            m = monitors[ns]
            sm = m.summary(paths[ns][-1], since[ns])
            stops = [x[len('stopping: '):] for x in modes[ns] if x.startswith('stopping: ')]
            blown = sorted({st.message for st in m.diag_log
                            if 'plant' in st.name and _level(st) >= ERROR
                            and 'simulation stopped' in st.message})
            dead = s.dead()
            if done[ns] and not dead:
                outcome = 'reached'
            elif modes[ns] and modes[ns][-1].startswith(('stopping: ', 'stopped: ')):
                outcome = 'NOT reached (ended in a safe stop)'
            else:
                outcome = 'NOT reached (diverged/other)'
            lines[ns] = lines.get(ns, '') + (
                f'{outcome}, error '
                f'{sm.final_error_m * 1e3:.1f} mm, safe stops {len(stops)}'
                + (f' ({"; ".join(stops)})' if stops else '')
                + f', resumes {sum(x == "resume" for x in modes[ns])}, blow-ups {len(blown)}, '
                f'odom {sm.odom_rate_hz:.1f} Hz, effort_cmd {sm.effort_rate_hz:.1f} Hz, '
                f'{sm.duration_s:.1f} s' + (f', died: {dead}' if dead else ''))
    finally:
        for ns in reversed(ROBOTS):            # the executor's owner last
            if ns in monitors:
                monitors[ns].close()
        clean = [s.stop() for s in stacks]
    if not all(clean):
        for s, ok in zip(stacks, clean):
            if not ok:
                lines[s.namespace.strip('/')] += f'; NOT stopped cleanly: {s.return_codes}'
    return lines, cpu, all(clean)


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.split('\n\n')[0])
    parser.add_argument('--runs', type=int, default=3, help='runs (3)')
    parser.add_argument('--timeout', type=float, default=60.0,
                        help='wall seconds from the goals to giving up (60)')
    parser.add_argument('--tolerance', type=float, default=0.005,
                        help='position tolerance at the goal [m] (0.005)')
    parser.add_argument('--path2', type=_parse_points, default=None,
                        help='robot2\'s goal path "x,y;x,y;..." [m] (default: '
                             + ';'.join(f'{x:g},{y:g}' for x, y in PATH2) + ')')
    parser.add_argument('--record', action='store_true', help='also start both recorders')
    parser.add_argument('--keep', default=None, help='keep the logs under this directory')
    args = parser.parse_args(argv)
    paths = {'robot1': [list(p) for p in DEFAULT_PATH],
             'robot2': [list(p) for p in (args.path2 or PATH2)]}
    os.environ.setdefault('ROS_DOMAIN_ID', str(40 + os.getpid() % 50))
    os.environ['ROS_AUTOMATIC_DISCOVERY_RANGE'] = 'LOCALHOST'
    print(f'machine: {os.cpu_count()} cores, load average {os.getloadavg()[0]:.2f} at start; '
          f'{time.strftime("%Y-%m-%d %H:%M")}; wall clock, recording '
          f'{"on" if args.record else "off"}, domain {os.environ["ROS_DOMAIN_ID"]}',
          flush=True)
    for ns in ROBOTS:
        print(f'  {ns} path: ' + ' -> '.join(f'({x:g}, {y:g})' for x, y in paths[ns]))
    for run in range(args.runs):
        if args.keep:
            base = Path(args.keep).resolve() / f'run{run + 1}'
            base.mkdir(parents=True, exist_ok=False)
            lines, cpu, _ = one_run(paths, args.timeout, args.tolerance, args.record, base)
        else:
            with tempfile.TemporaryDirectory(prefix='bench_two_robots_') as tmp:
                lines, cpu, _ = one_run(paths, args.timeout, args.tolerance, args.record,
                                        Path(tmp))
        print(f'run {run + 1}:')
        for ns in ROBOTS:
            print(f'  {ns}: {lines.get(ns, "(no result)")}')
        if cpu:
            print(f'  {"process":36s} {"rolling CPU %":>14s}')
            for name, value in cpu.items():
                print(f'  {name:36s} {value:14.1f}')
            for ns in ROBOTS:
                total = sum(v for k, v in cpu.items() if k.startswith(ns + '/'))
                print(f'  {ns + " total":36s} {total:14.1f}')
            both = sum(v for k, v in cpu.items() if k != '(monitor)')
            print(f'  {"both stacks":36s} {both:14.1f}   [the machine: '
                  f'{100 * os.cpu_count()} %]')
            print(f'  {"everything (with the monitor)":36s} {sum(cpu.values()):14.1f}',
                  flush=True)
    return 0


if __name__ == '__main__':
    sys.exit(main())
