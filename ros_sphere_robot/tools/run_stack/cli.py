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
run_stack: the main job - start the whole stack, roll it to a goal, summarise, stop cleanly.

Starts the four nodes (``plant_sim``, ``fat_controller``, ``trajectory_generator``,
``path_input``) and ``mcap_recorder``, each a separate process from its executable in
``<prefix>/lib/ros_sphere_robot/`` (where ``ros2 run`` looks), in one namespace, with the
installed ``config/<node>.yaml``. Once the stack is up it publishes the embedded default path
(or ``--path`` / ``--pose``) on ``<namespace>/goal_path`` (``goal_pose``), watches ``odom``,
``effort_cmd`` and ``diagnostics`` until the robot is at the goal and at rest (or the timeout),
prints a short summary (distance rolled, final error, peak torque, achieved rates, bag path),
stops every process with SIGINT (the recorder last, so the bag holds the whole run) and exits
0 on success, 1 on failure (goal not reached, a process died or did not stop cleanly, or the
plant reported a simulation failure: a blow-up or the gimbal singularity stops the simulation
for good, so the run ends at the plant's first such diagnostic instead of at the timeout).

This is our own small runner for one robot, not a clone of ``ros2 launch``; on a full ROS 2
install ``launch/stack.launch.py`` starts the same processes.

This module holds the command line (:func:`main`, :func:`run`, the argument parser) and the
default goal path :data:`DEFAULT_PATH`; the processes are a
:class:`~ros_sphere_robot.tools.run_stack.supervisor.Stack`, the goals and measurements a
:class:`~ros_sphere_robot.tools.run_stack.monitor.Monitor`.
"""

from __future__ import annotations

import argparse
import math
from pathlib import Path as FsPath
import re
import signal
import sys
import tempfile
import time
from typing import Sequence

from ros_sphere_robot.tools.run_stack.monitor import Monitor, RunSummary
from ros_sphere_robot.tools.run_stack.supervisor import Stack

__all__ = ['DEFAULT_PATH', 'main', 'run']

#: The embedded default goal path [m] in the floor frame 'odom' (the plant starts at (0, 0)):
#: 1 m along +x, 1 m at 37 deg, 0.8 m along +x - 2.8 m with two stops. Headings stay near the
#: shell's initial x axis, away from the gimbal singularity (docs/operation.md).
DEFAULT_PATH = ((0.0, 0.0), (1.0, 0.0), (1.8, 0.6), (2.6, 0.6))


def _parse_points(text: str) -> list[tuple[float, float]]:
    try:
        points = [tuple(float(v) for v in p.split(',')) for p in text.split(';') if p.strip()]
    except ValueError as exc:
        raise argparse.ArgumentTypeError(f'--path must be "x,y;x,y;...": {exc}') from None
    if any(len(p) != 2 for p in points):
        raise argparse.ArgumentTypeError('--path must be "x,y;x,y;..." (two numbers a pose)')
    return points  # type: ignore[return-value]


def _parse_pose(text: str) -> tuple[float, ...]:
    try:
        values = tuple(float(v) for v in text.split(','))
    except ValueError as exc:
        raise argparse.ArgumentTypeError(f'--pose must be "x,y,qx,qy,qz,qw": {exc}') from None
    if len(values) != 6:
        raise argparse.ArgumentTypeError('--pose must be "x,y,qx,qy,qz,qw"')
    return values


def _parser() -> argparse.ArgumentParser:
    parser = argparse.ArgumentParser(
        prog='run_stack', description=__doc__.strip().split('\n\n')[0],
        formatter_class=argparse.RawDescriptionHelpFormatter,
        epilog='The default path: ' + ' -> '.join(f'({x:g}, {y:g})' for x, y in DEFAULT_PATH)
               + ' [m].\nExample: run_stack --namespace robot1 --path "0,0;1,0;1.5,0.5"')
    parser.add_argument('--namespace', default='robot1', help='robot namespace (robot1)')
    goal = parser.add_mutually_exclusive_group()
    goal.add_argument('--path', type=_parse_points, default=None,
                      help='goal path "x,y;x,y;..." [m] in frame odom (default: embedded)')
    goal.add_argument('--pose', type=_parse_pose, default=None,
                      help='goal pose "x,y,qx,qy,qz,qw" instead of a path')
    parser.add_argument('--timeout', type=float, default=90.0,
                        help='give up this long after sending the goal [s of the stack clock] '
                             '(90)')
    parser.add_argument('--tolerance', type=float, default=0.05,
                        help='position tolerance at the goal [m] (0.05)')
    parser.add_argument('--orientation-tolerance', type=float, default=0.035,
                        help='shell orientation tolerance at a goal pose [rad] (0.035, 2 deg: '
                             "path_input's pose_goal.orientation_tolerance_rad)")
    parser.add_argument('--rest-speed', type=float, default=0.01,
                        help='speed below which the robot is at rest [m/s] (0.01)')
    parser.add_argument('--hold', type=float, default=0.5,
                        help='time at the goal and at rest before success [s] (0.5)')
    parser.add_argument('--bag-dir', default='bags',
                        help='directory for the bag and the process logs (bags)')
    parser.add_argument('--no-record', action='store_true', help='do not start the recorder')
    parser.add_argument('--params-file', action='append', default=[],
                        help='extra parameter YAML for every node (repeatable)')
    clock = parser.add_mutually_exclusive_group()
    clock.add_argument('--real-time-factor', type=float, default=1.0,
                       help='simulated seconds per wall second (1.0): the plant is the clock '
                            '(/clock), in lockstep with the controller, so the 200 Hz loop is '
                            'exact whatever the machine load (a busy machine slows the clock)')
    clock.add_argument('--wall-clock', action='store_true',
                       help='run every node on wall-clock time instead, as on the robot (the '
                            'loop then depends on the machine keeping up with 200 Hz)')
    return parser


def _print(text: str) -> None:
    print(f'run_stack: {text}', flush=True)


def run(args: argparse.Namespace) -> int:
    """Run the main job with parsed arguments; return the exit code."""
    from rclpy.executors import ExternalShutdownException
    stamp = time.strftime('%Y_%m_%d-%H_%M_%S')
    base = FsPath(args.bag_dir).resolve()
    base.mkdir(parents=True, exist_ok=True)
    run_dir = FsPath(tempfile.mkdtemp(prefix=f'run_stack_{stamp}_', dir=base))
    rtf = None if args.wall_clock else args.real_time_factor
    if rtf is not None and not (math.isfinite(rtf) and 0.0 < rtf <= 100.0):
        _print(f'--real-time-factor must be in (0, 100], got {rtf}')
        return 2
    stack = Stack(args.namespace, run_dir / 'logs', record=not args.no_record,
                  bag_path=run_dir / 'bag', params_files=args.params_file,
                  real_time_factor=rtf, lockstep=not args.wall_clock)
    if args.pose is not None:
        goal_xy, goal_q = args.pose[:2], args.pose[2:]
    else:
        points = args.path if args.path is not None else [list(p) for p in DEFAULT_PATH]
        goal_xy, goal_q = points[-1], None
    monitor = None
    interrupted = False
    since = None
    summary = RunSummary()
    previous = signal.signal(signal.SIGTERM, signal.default_int_handler)
    try:
        _print(f'starting {", ".join(stack.executables)} in {stack.namespace} '
               f'(logs: {stack.log_dir})')
        stack.start()
        monitor = Monitor(args.namespace)
        n_subs = 1 + 1 + (1 if stack.record else 0)  # controller, us, the recorder
        if not monitor.wait_ready(n_subs, 120.0, stack):
            if monitor.plant_failure is not None:
                _print("the plant's simulation failed before the goal was sent: "
                       f'{monitor.plant_failure}')
                return 1
            _print(f'the stack did not come up; dead: {stack.dead() or "none"}')
            for exe in stack.executables:
                _print(f'--- {exe} ---\n{stack.log_tail(exe)}')
            return 1
        since = time.monotonic()
        if args.pose is not None:
            _print(f'stack up; sending goal pose {args.pose} on {stack.namespace}/goal_pose')
            sends = monitor.deliver(lambda: monitor.send_pose(goal_xy, goal_q))
        else:
            _print(f'stack up; sending a goal path of {len(points)} poses on '
                   f'{stack.namespace}/goal_path')
            sends = monitor.deliver(lambda: monitor.send_path(points))
        if sends != 1:
            _print('path_input did not answer the goal' if not sends
                   else f'the goal was answered after {sends} sends')
        scale = 1.0 / (rtf or 1.0)  # wall seconds per second of the stack's clock
        # A failed plant never moves again: waiting out the timeout would only hide it.
        reached = monitor.spin_until(
            lambda: bool(stack.dead()) or monitor.plant_failure is not None or (
                bool(monitor.plans) and monitor.at_goal(
                    goal_xy, args.tolerance, args.rest_speed, args.hold, since, goal_q,
                    args.orientation_tolerance)),
            args.timeout * scale)
        summary.reached = reached and not stack.dead() and monitor.plant_failure is None
        if stack.dead():
            _print(f'process(es) died: {stack.dead()}')
        if monitor.plant_failure is not None:
            _print(f"the plant's simulation failed, stopping the run: {monitor.plant_failure}")
    except (KeyboardInterrupt, ExternalShutdownException):
        # Ctrl-C: rclpy's handler shuts the context down (or Python raises KeyboardInterrupt).
        interrupted = True
        _print('interrupted; stopping the stack')
    finally:
        signal.signal(signal.SIGTERM, previous)
        if monitor is not None:
            if since is not None:
                reached = summary.reached
                summary = monitor.summary(goal_xy, since, goal_q)
                summary.reached = reached
            monitor.close()
        summary.stopped_cleanly = stack.stop()
        if stack.record and (stack.bag_path / 'metadata.yaml').is_file():
            summary.bag = str(stack.bag_path)
    for line in summary.lines():
        _print(line)
    if not summary.stopped_cleanly:
        _print(f'return codes: {stack.return_codes}')
    for name, (level, message) in sorted(summary.diagnostics.items()):
        if level != 0:
            _print(f'diagnostic {name}: level {level}: {message}')
    ok = summary.reached and summary.stopped_cleanly and not interrupted
    return 0 if ok else 1


def _attach_values(argv: Sequence[str]) -> list[str]:
    """
    Write ``--pose V`` / ``--path V`` as ``--pose=V`` when V starts with a minus sign.

    argparse takes ``-0.3,0,0,0,0,1`` for an option (only a lone negative number is
    recognised as a value), so ``--pose -0.3,...`` would be refused as written.
    """
    out: list[str] = []
    for arg in argv:
        if out and out[-1] in ('--pose', '--path') and re.match(r'-[\d.]', arg):
            out[-1] = f'{out[-1]}={arg}'
        else:
            out.append(arg)
    return out


def main(argv: Sequence[str] | None = None) -> int:
    """Entry point of ``run_stack`` (``--help`` prints the usage)."""
    args = _parser().parse_args(_attach_values(sys.argv[1:] if argv is None else argv))
    return run(args)
