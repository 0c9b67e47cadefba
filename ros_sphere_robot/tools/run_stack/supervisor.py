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
The stack's processes: start the real executables, log them, stop them cleanly.

:class:`Stack` starts the nodes of one robot (``plant_sim``, ``fat_controller``,
``trajectory_generator``, ``path_input``) and ``mcap_recorder``, each a separate process from
its executable in ``<prefix>/lib/ros_sphere_robot/`` (where ``ros2 run`` looks), in one
namespace, with the installed ``config/<node>.yaml``, each logging to a file; options run the
stack on simulated time in lockstep. It stops them with SIGINT (the recorder last).
:class:`WatchedProcess` is one executable as a process whose output is read line by line (for
tests and benchmarks that wait for log lines and time a stop). Also the stack's constants and
paths: :data:`STACK_EXECUTABLES`, :data:`RECORDER`, :func:`stack_environment` (Fast DDS over
UDP only: :mod:`~ros_sphere_robot.tools.run_stack.dds`), :func:`executable_path`,
:func:`config_path`.
"""

from __future__ import annotations

import os
from pathlib import Path as FsPath
import re
import signal
import subprocess
import threading
import time
from typing import Any, Mapping, Sequence

from ros_sphere_robot.tools.run_stack.dds import dds_overrides

__all__ = ['PACKAGE', 'RECORDER', 'STACK_EXECUTABLES', 'Stack',
           'WatchedProcess', 'config_path', 'executable_path', 'stack_environment']

PACKAGE = 'ros_sphere_robot'
#: Started in this order (the plant first: everything else waits for its state).
STACK_EXECUTABLES = ('plant_sim', 'fat_controller', 'trajectory_generator', 'path_input')
RECORDER = 'mcap_recorder'


def stack_environment(base: Mapping[str, str] | None = None) -> dict[str, str]:
    """
    Return the environment of the stack's processes: ``base`` (os.environ), DDS over UDP only.

    The DDS variables are :func:`~ros_sphere_robot.tools.run_stack.dds.dds_overrides`'.
    """
    env = dict(os.environ if base is None else base)
    env.update(dds_overrides(env))
    return env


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
        self.log_paths: dict[str, list[FsPath]] = {}  # per process: its logs, oldest first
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
            self.log_paths[exe] = [self.log_dir / f'{exe}.log']
            log = open(self.log_paths[exe][0], 'wb')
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
        self.log_paths.setdefault(exe, []).append(path)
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
        """
        Return the last lines of one process's logs.

        A restarted process has a log per run: the last ``lines`` lines of each, oldest
        first, the later ones under a ``(restarted: <file>)`` line.
        """
        parts = []
        for k, path in enumerate(self.log_paths.get(exe, [self.log_dir / f'{exe}.log'])):
            if not path.is_file():
                continue
            tail = '\n'.join(path.read_text(errors='replace').splitlines()[-lines:])
            parts.append(f'(restarted: {path.name})\n{tail}' if k else tail)
        return '\n'.join(parts)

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


class WatchedProcess:
    """
    One executable as a process of its own session, its output read line by line.

    For tests and benchmarks that wait for a log line, signal the process and time its stop:
    stdout and stderr are read (text) by a thread into :attr:`lines`.

    Parameters
    ----------
    cmd : sequence of str
        The command line (``cmd[0]`` the executable, e.g. from :func:`executable_path`).
    env : mapping, optional
        The process's environment (default: :func:`stack_environment` with
        ``PYTHONUNBUFFERED=1``, so that Python's output arrives line by line).

    Attributes
    ----------
    popen : subprocess.Popen
        The process.
    exe : str
        The executable's name (the last component of ``cmd[0]``).
    lines : list of str
        The output lines read so far, without their newlines.
    signalled_at, exited_at : float or None
        Monotonic times of the first :meth:`signal` and of the exit seen by :meth:`poll`.

    """

    def __init__(self, cmd: Sequence[str], env: Mapping[str, str] | None = None) -> None:
        if env is None:
            env = dict(stack_environment(), PYTHONUNBUFFERED='1')
        self.exe = FsPath(cmd[0]).name
        self.popen = subprocess.Popen(list(cmd), stdout=subprocess.PIPE,
                                      stderr=subprocess.STDOUT, stdin=subprocess.DEVNULL,
                                      env=dict(env), text=True, start_new_session=True)
        self.lines: list[str] = []
        self.signalled_at: float | None = None
        self.exited_at: float | None = None
        self._reader = threading.Thread(target=self._read, daemon=True)
        self._reader.start()

    def _read(self) -> None:
        for line in self.popen.stdout:
            self.lines.append(line.rstrip('\n'))

    def logged(self, pattern: str) -> bool:
        """Return whether a line read so far matches the regular expression ``pattern``."""
        return any(re.search(pattern, line) for line in list(self.lines))

    def signal(self, sig: int) -> None:
        """Send ``sig`` (by PID); the first one sets :attr:`signalled_at`."""
        if self.signalled_at is None:
            self.signalled_at = time.monotonic()
        self.popen.send_signal(sig)

    def poll(self) -> bool:
        """Return whether the process has exited (the first time seen sets :attr:`exited_at`)."""
        if self.exited_at is None and self.popen.poll() is not None:
            self.exited_at = time.monotonic()
        return self.exited_at is not None

    def wait_exit(self, timeout_s: float) -> bool:
        """Wait up to ``timeout_s`` for the exit, polling every 2 ms; return whether it came."""
        end = time.monotonic() + timeout_s
        while not self.poll() and time.monotonic() < end:
            time.sleep(0.002)
        return self.poll()

    @property
    def stop_s(self) -> float:
        """Return the time from the first signal to the exit [s] (both must have happened)."""
        return self.exited_at - self.signalled_at

    def output(self) -> str:
        """Return every line read, joined (waits up to 10 s for the reader to reach the end)."""
        self._reader.join(10.0)
        return '\n'.join(self.lines)

    def kill(self) -> None:
        """SIGKILL the process if it still runs, and reap it."""
        if self.popen.poll() is None:
            self.popen.kill()
            self.popen.wait(10.0)
        self.poll()
