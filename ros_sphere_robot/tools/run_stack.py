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

The classes :class:`Stack` (processes) and :class:`Monitor` (an rclpy node that sends goals and
measures) are reused by the integration tests.
"""

from __future__ import annotations

import argparse
from dataclasses import dataclass, field
import math
import os
from pathlib import Path as FsPath
import re
import signal
import subprocess
import sys
import tempfile
import time
from typing import Any, Callable, Mapping, Sequence

__all__ = ['DDS_TRANSPORT_ENV', 'DEFAULT_PATH', 'STACK_EXECUTABLES', 'Stack', 'Monitor',
           'RunSummary', 'main', 'stack_environment']

PACKAGE = 'ros_sphere_robot'
#: Started in this order (the plant first: everything else waits for its state).
STACK_EXECUTABLES = ('plant_sim', 'fat_controller', 'trajectory_generator', 'path_input')
RECORDER = 'mcap_recorder'
#: Fast DDS's builtin transports for the stack's processes unless the environment chooses:
#: UDP over loopback. Fast DDS 2.14's shared-memory transport (Jazzy's) can leave a node
#: restarted after a crash receiving nothing (eProsima/Fast-DDS#5053, seen here: a restarted
#: controller never got /clock), and its port health check can stall unrelated publishers for
#: 333 ms when a participant joins (eProsima/Fast-DDS#6535). Measured cost: arrival->command
#: p99 0.71 ms instead of 0.57 ms, 2-3 % of a core more per loop node (docs/operation.md).
DDS_TRANSPORT_ENV = {'FASTDDS_BUILTIN_TRANSPORTS': 'UDPv4'}


def stack_environment(base: Mapping[str, str] | None = None) -> dict[str, str]:
    """Return the environment of the stack's processes: ``base`` (os.environ) + the defaults."""
    env = dict(os.environ if base is None else base)
    for key, value in DDS_TRANSPORT_ENV.items():
        env.setdefault(key, value)
    return env


#: The embedded default goal path [m] in the floor frame 'odom' (the plant starts at (0, 0)):
#: 1 m along +x, 1 m at 37 deg, 0.8 m along +x - 2.8 m with two stops. Headings stay near the
#: shell's initial x axis, away from the gimbal singularity (docs/operation.md).
DEFAULT_PATH = ((0.0, 0.0), (1.0, 0.0), (1.8, 0.6), (2.6, 0.6))
_NS = 1_000_000_000
#: How plant_sim's diagnostic message starts once its simulation has failed (blow-up, gimbal
#: singularity; level ERROR): the state is frozen from then on, until its ``reset`` service.
PLANT_FAILURE_PREFIX = 'simulation stopped'


def executable_path(name: str) -> FsPath:
    """Return ``<prefix>/lib/ros_sphere_robot/<name>`` (``ros2 run``'s location)."""
    from ament_index_python.packages import get_package_prefix
    return FsPath(get_package_prefix(PACKAGE)) / 'lib' / PACKAGE / name


def config_path(name: str) -> FsPath:
    """Return the installed ``share/ros_sphere_robot/config/<name>.yaml``."""
    from ament_index_python.packages import get_package_share_directory
    return FsPath(get_package_share_directory(PACKAGE)) / 'config' / f'{name}.yaml'


class Stack:
    """
    The stack's processes: start them namespaced, stop them with SIGINT (by PID).

    Parameters
    ----------
    namespace : str
        Robot namespace, e.g. ``'robot1'`` (leading slash optional).
    log_dir : path
        Each process writes ``<log_dir>/<exe>.log`` (stdout and stderr).
    record : bool
        Also start ``mcap_recorder``.
    bag_path : path, optional
        Bag directory the recorder creates (must not exist); default
        ``<log_dir>/bag``.
    params_files : sequence of path
        Extra parameter YAMLs for every node, after the installed defaults.
    node_args : dict, optional
        Extra ROS arguments per executable (e.g. ``{'plant_sim': ['-p', 'x:=1.0']}``).
    executables : sequence of str
        The nodes to start (default: the four of the stack).
    real_time_factor : float, optional
        Run on simulated time: the plant publishes the clock (``publish_clock``) at this many
        simulated seconds per wall second, every other node uses ``use_sim_time``, and
        ``/clock`` is remapped into the namespace (so several robots keep separate clocks);
        None (default of this class): wall-clock time.
    lockstep : bool
        With ``real_time_factor``: the plant waits for the controller's command every step
        (``lockstep``; the controller computes on each state, ``trigger_on_state``). The
        ``run_stack`` command uses simulated time at 1.0 in lockstep (``--wall-clock``: none).

    """

    def __init__(self, namespace: str, log_dir: os.PathLike | str, record: bool = True,
                 bag_path: os.PathLike | str | None = None,
                 params_files: Sequence[os.PathLike | str] = (),
                 node_args: dict[str, list[str]] | None = None,
                 executables: Sequence[str] = STACK_EXECUTABLES,
                 real_time_factor: float | None = None, lockstep: bool = False) -> None:
        self.namespace = '/' + namespace.strip('/')
        self.log_dir = FsPath(log_dir)
        self.record = record
        self.bag_path = FsPath(bag_path) if bag_path else self.log_dir / 'bag'
        self.params_files = [FsPath(p) for p in params_files]
        self.node_args = dict(node_args or {})
        self.executables = list(executables) + ([RECORDER] if record else [])
        self.real_time_factor = real_time_factor
        self.lockstep = lockstep and real_time_factor is not None
        self.procs: dict[str, subprocess.Popen] = {}
        self.return_codes: dict[str, int | None] = {}

    def command(self, exe: str) -> list[str]:
        """Return the command line of one executable."""
        cmd = [str(executable_path(exe)), '--ros-args', '-r', f'__ns:={self.namespace}']
        cfg = config_path(exe)
        if cfg.is_file():
            cmd += ['--params-file', str(cfg)]
        for extra in self.params_files:
            cmd += ['--params-file', str(extra)]
        if exe == RECORDER:
            cmd += ['-p', f'bag_name:={self.bag_path}']
        if self.real_time_factor is not None:
            cmd += ['-r', f'/clock:={self.namespace}/clock']
            if exe == 'plant_sim':
                cmd += ['-p', 'publish_clock:=true',
                        '-p', f'real_time_factor:={float(self.real_time_factor)!r}']
            else:
                cmd += ['-p', 'use_sim_time:=true']
        if self.lockstep:
            # Each 5 ms step waits for the command computed from the state of the step before,
            # so the loop is the in-process harness's sampled-data loop whatever the machine
            # load (a starved machine slows the simulated clock down instead).
            if exe == 'plant_sim':
                cmd += ['-p', 'lockstep:=true']
            elif exe == 'fat_controller':
                cmd += ['-p', 'trigger_on_state:=true']
        return cmd + list(self.node_args.get(exe, []))

    def start(self) -> None:
        """Start every process (each in its own session, so a terminal Ctrl-C reaches us)."""
        self.log_dir.mkdir(parents=True, exist_ok=True)
        for exe in self.executables:
            log = open(self.log_dir / f'{exe}.log', 'wb')
            try:
                self.procs[exe] = subprocess.Popen(self.command(exe), stdout=log,
                                                   stderr=subprocess.STDOUT,
                                                   stdin=subprocess.DEVNULL,
                                                   env=stack_environment(),
                                                   start_new_session=True)
            finally:
                log.close()

    def restart(self, exe: str, sig: int = signal.SIGKILL) -> FsPath:
        """
        Kill one process with ``sig`` (by PID; default SIGKILL, a crash) and start it again.

        The same command line; the new process logs to ``<exe>.<n>.log`` (n = 1, 2, ...), the
        path returned. For fault-injection tests: a restarted node reads only what its
        peers and the latched topics give it.
        """
        proc = self.procs[exe]
        if proc.poll() is None:
            proc.send_signal(sig)
            proc.wait(30.0)
        n = 1
        while (self.log_dir / f'{exe}.{n}.log').exists():
            n += 1
        path = self.log_dir / f'{exe}.{n}.log'
        with open(path, 'wb') as log:
            self.procs[exe] = subprocess.Popen(self.command(exe), stdout=log,
                                               stderr=subprocess.STDOUT,
                                               stdin=subprocess.DEVNULL,
                                               env=stack_environment(),
                                               start_new_session=True)
        return path

    def dead(self) -> dict[str, int]:
        """Return ``{exe: return code}`` of the processes that have exited."""
        return {exe: p.returncode for exe, p in self.procs.items() if p.poll() is not None}

    def stop_one(self, exe: str, timeout_s: float = 15.0,
                 sig: int = signal.SIGINT) -> int | None:
        """Send ``sig`` to one process (by PID), wait, escalate to SIGTERM then SIGKILL."""
        proc = self.procs.get(exe)
        if proc is None:
            return None
        if proc.poll() is None:
            proc.send_signal(sig)
            try:
                proc.wait(timeout_s)
            except subprocess.TimeoutExpired:
                proc.terminate()
                try:
                    proc.wait(5.0)
                except subprocess.TimeoutExpired:
                    proc.kill()
                    proc.wait(5.0)
                self.return_codes[exe] = None  # did not stop cleanly
                return None
        self.return_codes[exe] = proc.returncode
        return proc.returncode

    def stop(self, timeout_s: float = 15.0) -> bool:
        """Stop everything with SIGINT, the recorder last; return whether all exited 0."""
        order = [e for e in reversed(STACK_EXECUTABLES) if e in self.procs]
        order += [e for e in self.procs if e not in order and e != RECORDER]
        if RECORDER in self.procs:
            order.append(RECORDER)
        for exe in order:
            if exe not in self.return_codes:
                self.stop_one(exe, timeout_s)
        return all(self.return_codes.get(e) == 0 for e in self.procs)

    def log_tail(self, exe: str, lines: int = 15) -> str:
        """Return the last lines of one process's log."""
        path = self.log_dir / f'{exe}.log'
        if not path.is_file():
            return ''
        return '\n'.join(path.read_text(errors='replace').splitlines()[-lines:])

    def log_tails(self, lines: int = 15) -> str:
        """Return the last lines of every process's log, each under a ``--- exe ---`` line."""
        return ''.join(f'\n--- {exe} ---\n{self.log_tail(exe, lines)}'
                       for exe in self.executables)

    def __enter__(self) -> Stack:
        """Start the stack."""
        self.start()
        return self

    def __exit__(self, *exc: Any) -> None:
        """Stop the stack (always)."""
        self.stop()


@dataclass
class RunSummary:
    """
    What one run measured (printed by ``run_stack``).

    Attributes
    ----------
    reached : bool
        At the goal (within tolerance) and at rest before the timeout.
    duration_s : float
        From publishing the goal to the end of the run [s].
    distance_m : float
        Distance rolled by the shell centre (sum of odometry steps) [m].
    final_error_m : float
        Distance of the final position from the goal [m].
    final_orientation_error_rad : float
        Angle from the goal orientation (goal poses only; nan otherwise) [rad].
    peak_torque_nm : float
        Largest |tau1| or |tau2| commanded [N m].
    odom_rate_hz, effort_rate_hz : float
        Achieved message rates of odom and effort_cmd while running [Hz].
    plans : int
        Planned trajectories received.
    diagnostics : dict
        Latest ``{status name: (level, message)}``.
    bag : str
        Bag directory ('' without recording).
    stopped_cleanly : bool
        Every process exited 0 after SIGINT.

    """

    reached: bool = False
    duration_s: float = math.nan
    distance_m: float = 0.0
    final_error_m: float = math.nan
    final_orientation_error_rad: float = math.nan
    peak_torque_nm: float = 0.0
    odom_rate_hz: float = math.nan
    effort_rate_hz: float = math.nan
    plans: int = 0
    diagnostics: dict[str, tuple[int, str]] = field(default_factory=dict)
    bag: str = ''
    stopped_cleanly: bool = False

    def lines(self) -> list[str]:
        """Return the summary as printable lines."""
        out = [f'goal reached and at rest: {"yes" if self.reached else "NO"} '
               f'({self.duration_s:.1f} s after the goal was sent, {self.plans} plan(s))',
               f'distance rolled: {self.distance_m:.3f} m',
               f'final position error: {self.final_error_m * 1e3:.1f} mm']
        if math.isfinite(self.final_orientation_error_rad):
            out.append(f'final orientation error: '
                       f'{math.degrees(self.final_orientation_error_rad):.2f} deg')
        out += [f'peak torque: {self.peak_torque_nm:.3f} N m',
                f'achieved rates: odom {self.odom_rate_hz:.1f} Hz, effort_cmd '
                f'{self.effort_rate_hz:.1f} Hz',
                f'bag: {self.bag or "(not recorded)"}',
                f'stopped cleanly: {"yes" if self.stopped_cleanly else "NO"}']
        return out


class Monitor:
    """
    An rclpy node in the robot's namespace: sends goals, measures odom, torques, diagnostics.

    Parameters
    ----------
    namespace : str
        Robot namespace.
    context : rclpy.context.Context, optional
        Context to use (default: a new one, initialised here, shut down by :meth:`close`).
    name : str
        Node name.
    share : Monitor, optional
        Another monitor whose context and executor this one joins (one spin serves both).

    """

    def __init__(self, namespace: str, context: Any = None, name: str = 'run_stack',
                 share: Monitor | None = None) -> None:
        import rclpy
        from rclpy.context import Context
        from rclpy.experimental import EventsExecutor
        from rclpy.node import Node
        from rclpy.task import Future

        from action_msgs.msg import GoalStatusArray
        from diagnostic_msgs.msg import DiagnosticArray
        from geometry_msgs.msg import PoseStamped
        from nav_msgs.msg import Odometry, Path
        from std_msgs.msg import Float64MultiArray
        from trajectory_msgs.msg import JointTrajectory

        from rclpy.qos import QoSProfile, ReliabilityPolicy

        from ros_sphere_robot.nodes.common import DIAGNOSTICS_QOS, LATCHED_QOS
        from ros_sphere_robot.nodes.goals import GOAL_STATUS_QOS
        from ros_sphere_robot.nodes.path_input_node import INPUT_QOS

        if share is not None:
            context = share.context
        self._own_context = context is None
        if context is None:
            context = Context()
            rclpy.init(context=context)
        self.context = context
        self.namespace = '/' + namespace.strip('/')
        self.node = Node(name, namespace=self.namespace, context=context)
        self._own_executor = share is None
        # The events executor and raw odom / effort_cmd (adapters.wire): the monitor shares
        # the machine's two cores with the stack it measures, so it takes little of them.
        self.executor = (EventsExecutor(context=context) if share is None
                         else share.executor)
        self._never = Future()
        self.executor.add_node(self.node)
        self.odom: list[tuple[float, float, float, tuple[float, ...], float]] = []
        self.odom_stamps: list[float] = []
        self.effort: list[tuple[float, float, float]] = []
        self.diagnostics: dict[str, Any] = {}
        self.diag_log: list[Any] = []
        self.diag_stamps: list[int] = []   # [ns] the header stamp of each diag_log entry
        #: ``'<status name>: <message>'`` of the plant's first simulation-failure diagnostic.
        self.plant_failure: str | None = None
        self.plans: list[Any] = []
        self.contact_paths: list[Any] = []
        n = self.node
        # Deep queues: a monitor starved of CPU for a moment catches up instead of losing
        # messages (reliable, keep_last; compatible with the publishers' profiles).
        deep = QoSProfile(depth=1000, reliability=ReliabilityPolicy.RELIABLE)
        n.create_subscription(Odometry, 'odom', self._on_odom, deep, raw=True)
        n.create_subscription(Float64MultiArray, 'effort_cmd', self._on_effort, deep, raw=True)
        n.create_subscription(DiagnosticArray, 'diagnostics', self._on_diag, DIAGNOSTICS_QOS)
        n.create_subscription(JointTrajectory, 'planned_trajectory', self.plans.append,
                              LATCHED_QOS)
        n.create_subscription(Path, 'contact_path', self.contact_paths.append, LATCHED_QOS)
        #: path_input's latched ``goal_status`` arrays, as received (newest last).
        self.goal_status: list[Any] = []
        n.create_subscription(GoalStatusArray, 'goal_status', self.goal_status.append,
                              GOAL_STATUS_QOS)
        self.path_pub = n.create_publisher(Path, 'goal_path', INPUT_QOS)
        self.pose_pub = n.create_publisher(PoseStamped, 'goal_pose', INPUT_QOS)
        self._pose_type = PoseStamped

    # --- measurement -------------------------------------------------------------------

    def _on_odom(self, data: bytes) -> None:
        from ros_sphere_robot.adapters.wire import decode_odometry
        stamp_ns, _, _, pose, twist = decode_odometry(data)
        vx, vy, vz = twist[:3]
        self.odom.append((time.monotonic(), pose[0], pose[1], tuple(pose[3:7]),
                          math.sqrt(vx * vx + vy * vy + vz * vz)))
        self.odom_stamps.append(stamp_ns * 1e-9)

    def _on_effort(self, data: bytes) -> None:
        from ros_sphere_robot.adapters.wire import decode_effort
        from ros_sphere_robot.core.errors import SphereRobotError
        try:
            tau = decode_effort(data)
        except SphereRobotError:
            return                         # not the stack's command: nothing to measure
        self.effort.append((time.monotonic(), float(tau[0]), float(tau[1])))

    def _on_diag(self, msg: Any) -> None:
        from ros_sphere_robot.adapters.diagnostics import ERROR
        stamp_ns = msg.header.stamp.sec * 1_000_000_000 + msg.header.stamp.nanosec
        for status in msg.status:
            self.diagnostics[status.name] = status
            self.diag_log.append(status)
            self.diag_stamps.append(stamp_ns)
            if (self.plant_failure is None and 'plant_sim' in status.name
                    and int.from_bytes(status.level, 'little') == ERROR
                    and status.message.startswith(PLANT_FAILURE_PREFIX)):
                self.plant_failure = f'{status.name}: {status.message}'

    def status_after(self, node: str, timeout_s: float, after_ns: int | None = None,
                     stack: Stack | None = None) -> Any:
        """
        Return the first status of ``<namespace>/<node>`` published after ``after_ns``.

        ``after_ns`` is on the publishing node's clock (default: the system clock now, the
        clock of a node on wall time, which a plant publishing ``/clock`` is). A status
        already in flight at the call is older than the call: only the array stamp tells.
        None when none came within ``timeout_s`` of wall time or a process of ``stack`` died.
        """
        if after_ns is None:
            after_ns = time.time_ns()
        prefix = f'{self.namespace}/{node}'
        seen = 0

        def found() -> Any:
            nonlocal seen
            for i in range(seen, len(self.diag_log)):
                if self.diag_stamps[i] > after_ns and self.diag_log[i].name.startswith(prefix):
                    return self.diag_log[i]
            seen = len(self.diag_log)
            return None
        self.spin_until(lambda: found() is not None or bool(stack and stack.dead()), timeout_s)
        return found()

    def lockstep_timeouts(self, stack: Stack | None = None,
                          timeout_s: float = 900.0) -> int | None:
        """
        Return the plant's ``lockstep_timeouts`` from a status published after this call.

        Steps the plant took without the controller's command once commands had come, each
        one a break of the sampled-data loop. None when ``stack`` is not in lockstep; raises
        ``TimeoutError`` when no plant status comes within ``timeout_s`` of wall time.
        """
        from ros_sphere_robot.adapters.diagnostics import values_from_status
        if stack is not None and not stack.lockstep:
            return None
        status = self.status_after('plant_sim', timeout_s, stack=stack)
        if status is None:
            raise TimeoutError(f'no plant_sim status in {self.namespace}')
        return int(values_from_status(status)['lockstep_timeouts'])

    def spin_on_stack_clock(self, cond: Callable[[], bool], sim_s: float,
                            stack: Stack | None = None, wall_cap_s: float = 900.0) -> bool:
        """
        Spin until ``cond()``, a process of ``stack`` dies, or the stack's clock advanced.

        The deadline is ``sim_s`` on the stack's clock (odom stamps): a loaded machine slows a
        lockstep stack down, which must not end a wait (``wall_cap_s`` only ends a stack that
        stopped altogether). Returns ``cond()``.
        """
        t0 = self.odom_stamps[-1]
        self.spin_until(lambda: cond() or bool(stack and stack.dead())
                        or self.odom_stamps[-1] >= t0 + sim_s, wall_cap_s)
        return cond()

    def pose_verdict(self, since_index: int) -> Any:
        """
        Return path_input's verdict on the goal pose sent at ``diag_log[since_index]``.

        Its status (``pose goal: ...`` when SUCCEEDED, ``... orientation tolerance not
        reached ...`` with a WARN when ABORTED), or None yet. Only a verdict after that goal's
        acceptance counts: the periodic status repeats the last one, the previous goal's too.
        """
        accepted = False
        for st in self.diag_log[since_index:]:
            if 'path_input' not in st.name:
                continue
            if st.message.startswith('goal_pose: contact path'):
                accepted = True
            elif accepted and (st.message.startswith('pose goal:')
                               or 'orientation tolerance not reached' in st.message):
                return st
        return None

    def goal_statuses(self) -> dict[int, int]:
        """
        Return ``{goal stamp [ns]: status}`` of the latest ``goal_status`` (empty if none).

        The status codes are ``action_msgs/GoalStatus``'s (1 accepted, 2 executing, 4
        succeeded, 5 canceled, 6 aborted); the stamp of a goal is the header stamp of its
        contact path.
        """
        if not self.goal_status:
            return {}
        from ros_sphere_robot.adapters.goal_status import status_array_to_records
        return {r.stamp_ns: r.status for r in status_array_to_records(self.goal_status[-1])}

    def set_parameters(self, node: str, values: dict[str, Any],
                       timeout_s: float = 60.0) -> list[Any]:
        """
        Set parameters of ``<namespace>/<node>`` through its ``set_parameters`` service.

        Returns the ``SetParametersResult`` of each (``successful``, ``reason``); raises
        ``TimeoutError`` when the service or its answer does not come within ``timeout_s``.
        """
        from rcl_interfaces.srv import SetParameters
        from rclpy.parameter import Parameter
        client = self.node.create_client(SetParameters,
                                         f'{self.namespace}/{node}/set_parameters')
        try:
            if not self.spin_until(client.service_is_ready, timeout_s):
                raise TimeoutError(f'{self.namespace}/{node}/set_parameters not available')
            future = client.call_async(SetParameters.Request(parameters=[
                Parameter(k, value=v).to_parameter_msg() for k, v in values.items()]))
            if not self.spin_until(future.done, timeout_s):
                raise TimeoutError(f'{self.namespace}/{node}/set_parameters did not answer')
            return list(future.result().results)
        finally:
            self.node.destroy_client(client)

    def spin_for(self, seconds: float) -> None:
        """Process callbacks for ``seconds``."""
        self.spin_until(lambda: False, seconds)

    def spin_until(self, cond: Callable[[], bool], timeout_s: float) -> bool:
        """Process callbacks until ``cond()`` or the timeout; return ``cond()``."""
        end = time.monotonic() + timeout_s
        while True:
            if cond():
                return True
            left = end - time.monotonic()
            if left <= 0.0:
                return False
            self.executor.spin_until_future_complete(self._never, timeout_sec=min(0.01, left))

    def position(self) -> tuple[float, float] | None:
        """Return the latest measured position, if any."""
        return (self.odom[-1][1], self.odom[-1][2]) if self.odom else None

    def wait_ready(self, n_odom_subscribers: int, timeout_s: float = 90.0,
                   stack: Stack | None = None) -> bool:
        """
        Wait until odometry flows and each node of the stack subscribes to its input.

        Readiness is by node: ``path_input`` on ``goal_path`` and ``goal_pose``,
        ``trajectory_generator`` on ``contact_path``, ``fat_controller`` on ``joint_states``
        (its odom is polled, by a hidden node of its own; counts of subscribers would be met
        by the recorder, which subscribes to every topic it sees). ``n_odom_subscribers`` is
        the least number of ``odom`` subscribers: the controller, this monitor and the
        recorder when recording. With a controller in the stack, its ``effort_cmd`` must flow
        too: the loop is closed. (In lockstep the plant's first state can reach a controller
        still discovering it and be lost; the plant then waits ``lockstep_timeout_s`` before
        it steps on, and a goal sent meanwhile waits as long for the robot's state.) Returns
        False at once when a process of ``stack`` dies or the plant reports a simulation
        failure.
        """
        wanted = {'goal_path': 'path_input', 'goal_pose': 'path_input',
                  'contact_path': 'trajectory_generator', 'joint_states': 'fat_controller'}
        if stack is not None:
            wanted = {t: n for t, n in wanted.items() if n in stack.executables}
        closed = stack is None or 'fat_controller' in stack.executables

        def subscribed(topic: str, node: str) -> bool:
            infos = self.node.get_subscriptions_info_by_topic(f'{self.namespace}/{topic}')
            return any(i.node_name == node for i in infos)

        def ready() -> bool:
            if stack is not None and stack.dead() or self.plant_failure is not None:
                return True
            return (bool(self.odom) and (bool(self.effort) or not closed)
                    and self.path_pub.get_subscription_count() > 0
                    and self.node.count_subscribers(self.namespace + '/odom')
                    >= n_odom_subscribers
                    and all(subscribed(t, n) for t, n in wanted.items()))
        return (self.spin_until(ready, timeout_s) and not (stack and stack.dead())
                and self.plant_failure is None)

    # --- goals -------------------------------------------------------------------------

    def send_path(self, points: Sequence[Sequence[float]], frame_id: str = 'odom') -> None:
        """Publish a goal path (list of (x, y)) on ``goal_path``."""
        from ros_sphere_robot.adapters.paths import xy_to_path
        self.path_pub.publish(xy_to_path(list(points), frame_id,
                                         self.node.get_clock().now().nanoseconds))

    def deliver(self, send: Callable[[], None], tries: int = 3, wait_s: float = 3.0) -> int:
        """
        Send a goal until path_input answers it; return the number of sends (0: no answer).

        path_input answers every goal at once with a diagnostic (contact path published,
        refused, or already there). A goal published the instant the publisher matched can
        still be lost while the reader has not matched the writer yet (volatile QoS keeps no
        history for it), so an unanswered goal is sent again after ``wait_s``.
        """
        for attempt in range(1, tries + 1):
            n0 = len(self.diag_log)
            send()

            def answered() -> bool:
                return any('path_input' in st.name and (
                    'contact path' in st.message or 'rejected' in st.message
                    or 'already at the goal' in st.message) for st in self.diag_log[n0:])
            if self.spin_until(answered, wait_s):
                return attempt
        return 0

    def send_pose(self, xy: Sequence[float], quaternion: Sequence[float],
                  frame_id: str = 'odom') -> None:
        """Publish a goal pose (position (x, y), shell orientation x, y, z, w)."""
        msg = self._pose_type()
        msg.header.frame_id = frame_id
        msg.header.stamp = self.node.get_clock().now().to_msg()
        msg.pose.position.x, msg.pose.position.y = float(xy[0]), float(xy[1])
        o = msg.pose.orientation
        o.x, o.y, o.z, o.w = (float(v) for v in quaternion)
        self.pose_pub.publish(msg)

    def at_goal(self, goal_xy: Sequence[float], tolerance_m: float, rest_speed_mps: float,
                hold_s: float, after: float, goal_quaternion: Sequence[float] | None = None,
                orientation_tolerance_rad: float = math.inf) -> bool:
        """
        Return whether the robot stayed at the goal and at rest for ``hold_s``.

        ``hold_s`` is in seconds of the stack's clock (odom stamps); only odometry received
        since the monotonic time ``after`` counts. With ``goal_quaternion`` (a goal pose) the
        shell's orientation must also be within ``orientation_tolerance_rad`` of it.
        """
        if not self.odom:
            return False
        from ros_sphere_robot.core.orientation import orientation_error
        t_end = self.odom_stamps[-1]
        for (arrival, x, y, q, speed), t in zip(reversed(self.odom),
                                                reversed(self.odom_stamps)):
            if arrival < after or math.hypot(x - goal_xy[0], y - goal_xy[1]) > tolerance_m \
                    or speed > rest_speed_mps:
                return False
            if goal_quaternion is not None \
                    and orientation_error(q, goal_quaternion) > orientation_tolerance_rad:
                return False
            if t <= t_end - hold_s:
                return True
        return False

    def summary(self, goal_xy: Sequence[float], since: float,
                goal_quaternion: Sequence[float] | None = None) -> RunSummary:
        """
        Measure the run since ``since`` (monotonic time of sending the goal).

        Rates are per second of the stack's clock: odom from its stamps, effort_cmd from its
        arrival times mapped onto that clock through the odom arrivals.
        """
        odom = [o for o in self.odom if o[0] >= since]
        s = RunSummary(plans=len(self.plans))
        if odom:
            s.distance_m = sum(math.hypot(b[1] - a[1], b[2] - a[2])
                               for a, b in zip(odom, odom[1:]))
            s.final_error_m = math.hypot(odom[-1][1] - goal_xy[0], odom[-1][2] - goal_xy[1])
            stamps = self.odom_stamps[len(self.odom) - len(odom):]
            s.duration_s = stamps[-1] - stamps[0]
            if len(stamps) > 1 and stamps[-1] > stamps[0]:
                s.odom_rate_hz = (len(stamps) - 1) / (stamps[-1] - stamps[0])
            if goal_quaternion is not None:
                from ros_sphere_robot.core.orientation import orientation_error
                s.final_orientation_error_rad = orientation_error(odom[-1][3], goal_quaternion)
        effort = [e for e in self.effort if e[0] >= since]
        if effort:
            s.peak_torque_nm = max(max(abs(e[1]), abs(e[2])) for e in effort)
        if len(effort) > 1 and len(self.odom) > 1:
            # effort_cmd has no stamp: map its arrival times onto the stack's clock through the
            # odom arrivals and stamps (a machine that runs the simulated clock slower than
            # real_time_factor would otherwise show as a low command rate).
            import numpy as np
            clock = np.interp([e[0] for e in effort], [o[0] for o in self.odom],
                              self.odom_stamps)
            if clock[-1] > clock[0]:
                s.effort_rate_hz = (len(effort) - 1) / float(clock[-1] - clock[0])
        s.diagnostics = {name: (int.from_bytes(st.level, 'little'), st.message)
                         for name, st in self.diagnostics.items()}
        return s

    def close(self) -> None:
        """Destroy the node (and the context if it was created here)."""
        import rclpy
        if self._own_executor:
            self.executor.shutdown()
        else:
            self.executor.remove_node(self.node)
        self.node.destroy_node()
        if self._own_context:
            rclpy.try_shutdown(context=self.context)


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


if __name__ == '__main__':
    raise SystemExit(main())
