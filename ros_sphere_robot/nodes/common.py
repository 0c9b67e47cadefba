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
Helpers shared by every node of the stack: QoS profiles, ``main``, diagnostics, watchdogs.

QoS profiles (one place, so publishers and subscribers always match)
--------------------------------------------------------------------
=================== ======================================================= ==================
profile              policy                                                  used for
=================== ======================================================= ==================
``LATCHED_QOS``      reliable, transient_local, keep_last 1                  plans, goal paths
``STATE_QOS``        reliable, volatile, keep_last 20 (100 ms at 200 Hz)      odom, joint_states
``COMMAND_QOS``      reliable, volatile, keep_last 20                        effort_cmd
``DIAGNOSTICS_QOS``  reliable, volatile, keep_last 10                        diagnostics
``MARKERS_QOS``      reliable, volatile, keep_last 5                         markers
``MODE_QOS``         reliable, transient_local, keep_last 10                 control_mode (every
                                                                             transition kept)
``CLOCK_QOS``        reliable, volatile, keep_last 10 (matches rclpy's        /clock
                     best-effort ``/clock`` subscriber as well)
=================== ======================================================= ==================

Run-time helpers
----------------
* :func:`run_node` is the body of every executable's ``main``: ``--help`` (argparse, after the
  ROS arguments are removed), one BLAS thread (:func:`limit_blas_threads`), ``rclpy.init``,
  :func:`spin` on the events executor, Ctrl-C and external shutdown, clean teardown.
* :func:`spin` runs a node on ``rclpy.experimental.EventsExecutor``: on these 2-core machines
  CPU per message is the budget, and the events executor takes a 200 Hz message for about a
  third of what ``rclpy.spin``'s wait-set executor costs (docs/operation.md, "CPU budget").
  Its subscription callbacks take the message only (rclpy 7.1.6 raises ``SystemError`` for a
  ``(msg, info)`` callback), and its ``spin()`` never returns on shutdown in 7.1.6, so the
  loop here spins in bounded slices.
* :func:`request_realtime` gives a loop node on the wall clock ``SCHED_FIFO`` priority
  (``nodes.realtime``), or one WARN saying why not.
* :class:`StalenessWatchdog` and :class:`RateMonitor` are plain Python (time is an argument,
  integer nanoseconds of the node's clock), so they are tested without ROS.
* :class:`StateRequest` gives a node that needs the robot's state only now and then (to plan
  from it) the current ``odom`` / ``joint_states`` on demand, instead of 200 Hz subscriptions
  that would cost it most of a core's tenth for messages it never reads.
* :class:`NodeDiagnostics` publishes one ``DiagnosticStatus`` per node on ``diagnostics`` at a
  fixed rate from a status callback, on the node clock; a steady (wall) timer watches that
  clock, so a node on simulated time whose ``/clock`` stopped (a dead plant) still reports:
  ERROR ``clock stopped (no /clock for N s)`` at the same rate, on wall time.
"""

from __future__ import annotations

import argparse
import atexit
from collections import deque
import ctypes
from dataclasses import dataclass
from functools import partial
import gc
import math
import signal
import sys
from typing import Any, Callable, Mapping, Sequence

from diagnostic_msgs.msg import DiagnosticArray
import numpy as np
import rclpy
from rclpy.clock import Clock, ClockType
from rclpy.executors import ExternalShutdownException
from rclpy.experimental import EventsExecutor
import rclpy.logging
from rclpy.node import Node
from rclpy.qos import DurabilityPolicy, HistoryPolicy, QoSProfile, ReliabilityPolicy
from rclpy.signals import SignalHandlerOptions
from rclpy.task import Future
from rclpy.utilities import remove_ros_args

from ros_sphere_robot.adapters.diagnostics import (array_to_msg, ERROR, OK, STALE,
                                                   status_to_msg, WARN)
from ros_sphere_robot.core.kernel_cache import cache_dir, kernels_cached
from ros_sphere_robot.nodes.realtime import request_fifo, SchedulingOutcome

__all__ = ['LATCHED_QOS', 'STATE_QOS', 'COMMAND_QOS', 'DIAGNOSTICS_QOS', 'MARKERS_QOS',
           'MODE_QOS', 'CLOCK_QOS', 'OK', 'WARN', 'ERROR', 'STALE', 'run_node', 'spin',
           'limit_blas_threads', 'StopRequest', 'stop_on_signals', 'report_fault',
           'request_realtime',
           'StalenessWatchdog', 'StatePairing', 'StateRequest', 'RateStats', 'RateMonitor',
           'DurationWindow', 'NodeDiagnostics', 'Status']


def _reliable(depth: int, latched: bool = False) -> QoSProfile:
    return QoSProfile(history=HistoryPolicy.KEEP_LAST, depth=depth,
                      reliability=ReliabilityPolicy.RELIABLE,
                      durability=(DurabilityPolicy.TRANSIENT_LOCAL if latched
                                  else DurabilityPolicy.VOLATILE))


LATCHED_QOS = _reliable(1, latched=True)
STATE_QOS = _reliable(20)
COMMAND_QOS = _reliable(20)
DIAGNOSTICS_QOS = _reliable(10)
MARKERS_QOS = _reliable(5)
MODE_QOS = _reliable(10, latched=True)
CLOCK_QOS = _reliable(10)

_NS = 1_000_000_000
_BLAS_THREAD_SETTERS = ('scipy_openblas_set_num_threads64_', 'scipy_openblas_set_num_threads',
                        'openblas_set_num_threads64_', 'openblas_set_num_threads')


def limit_blas_threads(n: int = 1) -> list[str]:
    """
    Limit every loaded OpenBLAS (numpy's and scipy's each have one) to ``n`` threads.

    A node does small linear algebra (3x3 ``expm``, 5x5 solves) at 200 Hz next to other
    processes on few cores; OpenBLAS's worker threads then only contend: measured here on
    2 shared cores, a 3x3 ``scipy.linalg.expm`` took 18 ms with the default threads and
    0.1 ms with one. ``OPENBLAS_NUM_THREADS=1`` in the environment does the same before start.

    Returns
    -------
    list of str
        The libraries that were limited (empty off Linux or without OpenBLAS).

    """
    try:
        with open('/proc/self/maps') as maps:
            paths = sorted({line.split()[-1] for line in maps
                            if 'openblas' in line.lower() and line.split()[-1].startswith('/')})
    except OSError:
        return []
    done = []
    for path in paths:
        try:
            lib = ctypes.CDLL(path)
        except OSError:
            continue
        for name in _BLAS_THREAD_SETTERS:
            setter = getattr(lib, name, None)
            if setter is not None:
                setter.argtypes = [ctypes.c_int]
                setter(int(n))
                done.append(path)
                break
    return done


def run_node(node_cls: Callable[[], Node], argv: Sequence[str] | None = None,
             description: str | None = None) -> int:
    """
    Run one node until Ctrl-C or external shutdown: the body of every executable's ``main``.

    Parameters
    ----------
    node_cls : callable
        Builds the node (called with no arguments after ``rclpy.init``).
    argv : sequence of str, optional
        Command line including the program name (default ``sys.argv``). ROS arguments
        (``--ros-args ...``) are passed to ``rclpy.init``; the rest is parsed by argparse, so
        ``--help`` prints a usage and exits 0 without starting ROS.
    description : str, optional
        Text of ``--help`` (default: the first paragraph of the node class docstring).

    Returns
    -------
    int
        Process exit code (0 on a normal or Ctrl-C shutdown).

    """
    argv = list(sys.argv if argv is None else argv)
    if description is None:
        doc = (getattr(node_cls, '__doc__', None) or '').strip()
        description = doc.split('\n\n')[0] if doc else None
    parser = argparse.ArgumentParser(
        prog=argv[0].rsplit('/', 1)[-1] if argv else None, description=description,
        epilog='ROS arguments follow --ros-args, e.g. --ros-args -r __ns:=/robot1 '
               '-p use_sim_time:=true --params-file config/<node>.yaml',
        formatter_class=argparse.RawDescriptionHelpFormatter)
    parser.parse_args(remove_ros_args(argv)[1:])
    limit_blas_threads(1)
    rclpy.init(args=argv, signal_handler_options=SignalHandlerOptions.NO)
    stop = stop_on_signals()
    node = None
    try:
        if not kernels_cached():
            rclpy.logging.get_logger(parser.prog or 'ros_sphere_robot').info(
                f'first start: compiling the numerical kernels into {cache_dir()} (once per '
                'installation; a minute or two on a 2-core machine)')
        node = node_cls()
        if hasattr(node, 'request_realtime_scheduling'):
            node.request_realtime_scheduling()      # a loop node (request_realtime)
        spin(node, until=stop)
    except (KeyboardInterrupt, ExternalShutdownException):
        pass
    except Exception as exc:  # noqa: B902 - any error, but only the shutdown race is benign
        if rclpy.ok():
            raise
        # Someone shut the context down (rclpy.shutdown) while the executor was taking a
        # message (rclpy then raises from take_message): the node is stopping, not failing.
        print(f'{parser.prog}: stopped during shutdown ({type(exc).__name__}: {exc})',
              file=sys.stderr)
    finally:
        if node is not None:
            node.destroy_node()
        rclpy.try_shutdown()
    return 0


class StopRequest:
    """A flag set by SIGINT / SIGTERM (:func:`stop_on_signals`); :func:`spin` polls it."""

    def __init__(self) -> None:
        self.signal: int | None = None

    def done(self) -> bool:
        """Whether a stop was requested."""
        return self.signal is not None


#: The process's stop request, once :func:`stop_on_signals` installed it.
_PROCESS_STOP: StopRequest | None = None


def report_fault(node: Node, text: str) -> None:
    """
    Log a peer's fault as ERROR, or as INFO once this process was asked to stop.

    A whole stack stopped at once (Ctrl-C in ``ros2 launch``) stops its nodes in any order:
    the plant then sees its controller go silent before it has stopped itself. That is the
    shutdown, not a fault, and the user asked for it: no ERROR line. What the node does about
    it (a drive safe stop, zero torque) is unchanged.
    """
    if _PROCESS_STOP is not None and _PROCESS_STOP.done():
        node.get_logger().info(f'{text} (stopping: the stack is shutting down)')
    else:
        node.get_logger().error(text)


def stop_on_signals() -> StopRequest:
    """
    Return a stop request that SIGINT and SIGTERM set (install the handlers).

    For a process whose ``rclpy.init`` had ``signal_handler_options=SignalHandlerOptions.NO``:
    rclpy's own handlers shut the context down at once, in the middle of whatever callback
    runs, which then fails to publish ("publisher's context is invalid") or raises
    ``KeyboardInterrupt`` inside ``destroy_node``. With these the executor finishes its
    callback and :func:`spin` returns within its slice; the node is destroyed and the context
    shut down after it, in order. A repeated signal changes nothing. The handler only sets a
    flag: completing an rclpy ``Future`` from a signal handler, inside a callback of the
    events executor, deadlocked that executor (measured here).

    It also makes the process's exit, whenever it comes, quick and immune to these signals
    (:func:`_exit_quickly`, an ``atexit`` handler).
    """
    global _PROCESS_STOP
    stop = _PROCESS_STOP = StopRequest()

    def on_signal(signum: int, _frame: object) -> None:
        if stop.signal is None:
            stop.signal = signum

    signal.signal(signal.SIGINT, on_signal)
    signal.signal(signal.SIGTERM, on_signal)
    atexit.unregister(_exit_quickly)        # once, however often a process asks
    atexit.register(_exit_quickly)
    return stop


def _exit_quickly() -> None:
    """
    At the interpreter's exit: ignore SIGINT / SIGTERM, and keep the collector off the heap.

    Python's finalization, which starts right after the ``atexit`` handlers, resets every
    signal it handles to the default action: a repeated Ctrl-C or a SIGTERM arriving then
    killed a node that had stopped cleanly (exit code -2 instead of 0, seen here in
    test/integration/test_shutdown.py). An ignored signal is left ignored. ``gc.freeze``
    takes every live object out of the collector's generations, so the collections of
    finalization do not walk the heap of numpy, scipy and numba: they took 0.2-1 s of CPU
    after the node was gone (a whole stop 2.2-2.6 s on the loaded 2-core machine, over the
    2 s it may take; with the freeze 0.2-0.9 s). Reference counting still frees the objects
    as the modules are cleared. Only an exiting process runs this: a test process that
    called :func:`run_node` keeps its handlers until its own exit.
    """
    signal.signal(signal.SIGINT, signal.SIG_IGN)
    signal.signal(signal.SIGTERM, signal.SIG_IGN)
    gc.freeze()


def spin(node: Node, slice_s: float = 0.25, until: StopRequest | None = None) -> None:
    """
    Execute ``node``'s callbacks on an ``EventsExecutor`` until ``until`` or a shutdown.

    Parameters
    ----------
    node : rclpy.node.Node
        The node; its context shutting down (``rclpy.shutdown``) also ends the spin.
    slice_s : float
        Longest single wait of the executor [s]: a stop request is seen within it (a
        shutdown wakes the executor at once).
    until : StopRequest, optional
        Stop when it is done (:func:`stop_on_signals`); default: only on shutdown.

    """
    executor = EventsExecutor(context=node.context)
    executor.add_node(node)
    never: Future = Future()
    try:
        while node.context.ok() and not (until is not None and until.done()):
            executor.spin_until_future_complete(never, timeout_sec=slice_s)
    finally:
        executor.remove_node(node)


def request_realtime(node: Node, priority: int, wall_clock: bool) -> SchedulingOutcome:
    """
    Give a loop node's process ``SCHED_FIFO`` at ``priority`` when it runs on the wall clock.

    Called by the executable (:func:`run_node`, through the node's
    ``request_realtime_scheduling``) once the node is built: its middleware threads exist,
    later threads inherit the policy, and a node built in a library user's or a test's
    process leaves that process's scheduling alone. On simulated time nothing is asked: the
    loop's timing is then the lockstep protocol's, and an unpaced lockstep pair at a
    real-time priority would leave the rest of the machine 5 % of its cores. One INFO when
    applied, one WARN with the reason when asked for and refused (the node runs on,
    time-shared).
    """
    if not wall_clock:
        return SchedulingOutcome(0, 0, 'simulated time (real-time scheduling is for the '
                                 'wall clock)')
    outcome = request_fifo(priority)
    if outcome.applied:
        node.get_logger().info(f'real-time scheduling: SCHED_FIFO priority {outcome.priority} '
                               f'on {outcome.threads} threads')
    elif priority > 0:
        node.get_logger().warning(f'real-time scheduling refused, running time-shared: '
                                  f'{outcome.reason}')
    return outcome


class StatePairing:
    """
    When a state-triggered update runs: once per joint_states, with an odom at least as new.

    The robot's state comes on two topics (``odom``, ``joint_states``) that may arrive in
    either order; an update on odometry one step older than the joints would make the closed
    loop depend on delivery timing. ``joints`` / ``odom`` take each arrival's stamp [ns] and
    return whether to update now: at the joints when an odom of the same stamp (or newer by at
    most ``max_lead_ns``: a source that stamps the two differently) is already in, else at the
    first such odom. An odom further ahead is of another timeline (a rebooted plant's clock
    starts again at 0, and its first joint_states can come before its first odom): it never
    completes a state. A backlog of joints is answered once, for the newest.
    """

    def __init__(self, max_lead_ns: int = 100_000_000) -> None:
        self._odom_ns: int | None = None
        self._joints_ns: int | None = None
        self._waiting = False
        self._max_lead_ns = max_lead_ns

    def _pairs(self, odom_ns: int | None, joints_ns: int) -> bool:
        return odom_ns is not None and joints_ns <= odom_ns <= joints_ns + self._max_lead_ns

    @property
    def waiting(self) -> bool:
        """Whether a joint_states waits for its odom."""
        return self._waiting

    def joints(self, stamp_ns: int) -> bool:
        """Record a joint_states stamp; return whether the update runs now."""
        self._joints_ns = stamp_ns
        self._waiting = not self._pairs(self._odom_ns, stamp_ns)
        return not self._waiting

    def odom(self, stamp_ns: int) -> bool:
        """Record an odom stamp; return whether it completes a waiting joint_states."""
        self._odom_ns = stamp_ns
        if self._waiting and self._joints_ns is not None \
                and self._pairs(stamp_ns, self._joints_ns):
            self._waiting = False
            return True
        return False


class StateRequest:
    """
    The robot's current state on demand: subscribe to the state topics only while asked.

    :meth:`request` subscribes (``STATE_QOS``, volatile: only messages published from then on
    arrive, so what comes is current); once one message of every topic is in, ``on_state`` is
    called with them (``{topic: message}``) and the subscriptions are retired (destroyed by a
    housekeeping timer, not inside their own callback). The robot's publishers are already
    known to the node's participant, so the first state arrives a few milliseconds after a
    request: a plan waits for it, and the node pays nothing between plans.

    Parameters
    ----------
    node : rclpy.node.Node
        The owning node.
    topics : mapping of str to message class
        Relative topic names and their types, e.g. ``{'odom': Odometry}``.
    on_state : callable
        Called with ``{topic: message}`` when every topic has delivered.

    """

    def __init__(self, node: Node, topics: Mapping[str, type],
                 on_state: Callable[[dict[str, Any]], None]) -> None:
        self._node = node
        self._topics = dict(topics)
        self._on_state = on_state
        self._subs: list[Any] = []
        self._retired: list[Any] = []
        self._got: dict[str, Any] = {}
        self._since_ns: int | None = None
        self.requests = 0
        node.create_timer(0.5, self._retire)

    @property
    def waiting(self) -> bool:
        """Whether a request is open."""
        return bool(self._subs)

    def waited_s(self, now_ns: int) -> float:
        """Return how long the open request has waited [s] (0 when none is open)."""
        return 0.0 if self._since_ns is None else (int(now_ns) - self._since_ns) / _NS

    def request(self, now_ns: int) -> None:
        """Ask for the current state (once; a second request while one is open is merged)."""
        if self._subs:
            return
        self.requests += 1
        self._got = {}
        self._since_ns = int(now_ns)
        generation = self.requests
        self._subs = [self._node.create_subscription(
            msg_type, name, partial(self._on_msg, generation, name), STATE_QOS)
            for name, msg_type in self._topics.items()]

    def cancel(self) -> None:
        """Drop the open request (nothing is delivered)."""
        self._retired += self._subs
        self._subs = []
        self._since_ns = None

    def _on_msg(self, generation: int, name: str, msg: Any) -> None:
        if not self._subs or generation != self.requests:
            return                        # a retired subscription's (older) message
        self._got[name] = msg
        if len(self._got) == len(self._topics):
            got = self._got
            self.cancel()
            self._on_state(got)

    def _retire(self) -> None:
        for sub in self._retired:
            self._node.destroy_subscription(sub)
        self._retired = []


class StalenessWatchdog:
    """
    Tell whether a stream is stale: nothing fed within ``timeout_s`` of the node's clock.

    Time is an argument (integer nanoseconds of the node clock), so the watchdog works with
    simulated time. A clock that jumps backwards (a restarted simulation or bag) makes the last
    feed time meaningless; it counts as stale until fed again.

    Parameters
    ----------
    timeout_s : float
        Maximum age of the last message [s], > 0.

    """

    def __init__(self, timeout_s: float) -> None:
        self.timeout_s = timeout_s
        self._last_ns: int | None = None
        self._was_stale = True
        self.count = 0

    @property
    def timeout_s(self) -> float:
        """Timeout [s]; may be changed at run time."""
        return self._timeout_ns / _NS

    @timeout_s.setter
    def timeout_s(self, value: float) -> None:
        if not (math.isfinite(value) and value > 0.0):
            raise ValueError(f'timeout_s must be positive and finite, got {value!r}')
        self._timeout_ns = int(round(value * _NS))

    def feed(self, now_ns: int) -> None:
        """Record that a message arrived at ``now_ns``."""
        self._last_ns = int(now_ns)
        self.count += 1

    def ever_fed(self) -> bool:
        """Return whether anything was ever fed."""
        return self._last_ns is not None

    def age_s(self, now_ns: int) -> float | None:
        """Return the age of the last message [s], or None if never fed."""
        if self._last_ns is None:
            return None
        return (int(now_ns) - self._last_ns) / _NS

    def is_stale(self, now_ns: int) -> bool:
        """Return whether the stream is stale at ``now_ns``."""
        if self._last_ns is None:
            return True
        age = int(now_ns) - self._last_ns
        return age < 0 or age > self._timeout_ns

    def stale_at(self, t_ns: int) -> bool:
        """
        Return whether the stream was stale at an earlier moment ``t_ns`` (a catch-up).

        Unlike :meth:`is_stale`, a feed later than ``t_ns`` means fresh, not a clock that ran
        backwards: it arrived during the span being caught up.
        """
        if self._last_ns is None:
            return True
        return int(t_ns) - self._last_ns > self._timeout_ns

    def check(self, now_ns: int) -> tuple[bool, bool]:
        """
        Return ``(stale, changed)``: the state at ``now_ns`` and whether it just flipped.

        ``changed`` lets a node log once per transition instead of once per tick.
        """
        stale = self.is_stale(now_ns)
        changed = stale != self._was_stale
        self._was_stale = stale
        return stale, changed


@dataclass(frozen=True)
class RateStats:
    """
    Achieved rate and period jitter of a periodic activity over a window.

    Attributes
    ----------
    count : int
        Number of periods measured.
    rate_hz : float
        Achieved mean rate [Hz] (nan when fewer than 2 ticks).
    period_error_p50_s, period_error_p99_s, period_error_max_s : float
        Percentiles of ``|period - nominal|`` [s].
    max_gap_periods : float
        Longest period divided by the nominal one [-].

    """

    count: int
    rate_hz: float
    period_error_p50_s: float
    period_error_p99_s: float
    period_error_max_s: float
    max_gap_periods: float

    def as_values(self, prefix: str = '') -> dict[str, Any]:
        """Return the figures as diagnostic key/values (milliseconds for errors)."""
        return {f'{prefix}rate_hz': self.rate_hz,
                f'{prefix}period_error_p50_ms': self.period_error_p50_s * 1e3,
                f'{prefix}period_error_p99_ms': self.period_error_p99_s * 1e3,
                f'{prefix}period_error_max_ms': self.period_error_max_s * 1e3,
                f'{prefix}max_gap_periods': self.max_gap_periods}


class RateMonitor:
    """
    Measure the achieved rate and period jitter of a periodic callback.

    Parameters
    ----------
    nominal_rate_hz : float
        The configured rate [Hz], > 0.
    window : int
        Number of most recent periods kept (default 2000: 10 s at 200 Hz).

    """

    def __init__(self, nominal_rate_hz: float, window: int = 2000) -> None:
        if not (math.isfinite(nominal_rate_hz) and nominal_rate_hz > 0.0):
            raise ValueError(f'nominal_rate_hz must be positive, got {nominal_rate_hz!r}')
        self.nominal_period_s = 1.0 / nominal_rate_hz
        self._periods: deque[int] = deque(maxlen=int(window))
        self._last_ns: int | None = None

    def reset(self) -> None:
        """Forget every period measured so far."""
        self._periods.clear()
        self._last_ns = None

    def tick(self, now_ns: int) -> None:
        """Record one occurrence at ``now_ns`` [ns]; a backwards clock restarts the window."""
        now_ns = int(now_ns)
        if self._last_ns is not None:
            if now_ns < self._last_ns:
                self._periods.clear()
            else:
                self._periods.append(now_ns - self._last_ns)
        self._last_ns = now_ns

    def stats(self) -> RateStats:
        """Return the figures over the current window."""
        if not self._periods:
            nan = float('nan')
            return RateStats(0, nan, nan, nan, nan, nan)
        p = np.asarray(self._periods, dtype=float) / _NS
        err = np.abs(p - self.nominal_period_s)
        mean = float(p.mean())
        return RateStats(count=int(p.size), rate_hz=1.0 / mean if mean > 0.0 else float('inf'),
                         period_error_p50_s=float(np.percentile(err, 50)),
                         period_error_p99_s=float(np.percentile(err, 99)),
                         period_error_max_s=float(err.max()),
                         max_gap_periods=float(p.max() / self.nominal_period_s))


class DurationWindow:
    """
    Percentiles of the most recent durations (latencies, compute times) for diagnostics.

    Parameters
    ----------
    size : int
        Number of most recent samples kept (default 2000: 10 s at 200 Hz).

    """

    def __init__(self, size: int = 2000) -> None:
        self._values = np.full(int(size), np.nan)
        self._count = 0

    def add(self, seconds: float) -> None:
        """Record one duration [s]."""
        self._values[self._count % self._values.size] = seconds
        self._count += 1

    def values(self, key: str) -> dict[str, float]:
        """Return ``{key}_p50_ms``, ``{key}_p99_ms``, ``{key}_max_ms`` (nan when empty)."""
        v = self._values[:min(self._count, self._values.size)]
        if v.size == 0:
            nan = float('nan')
            return {f'{key}_p50_ms': nan, f'{key}_p99_ms': nan, f'{key}_max_ms': nan}
        return {f'{key}_p50_ms': float(np.percentile(v, 50)) * 1e3,
                f'{key}_p99_ms': float(np.percentile(v, 99)) * 1e3,
                f'{key}_max_ms': float(v.max()) * 1e3}


@dataclass(frozen=True)
class Status:
    """
    Health of a node at one instant: what :class:`NodeDiagnostics` publishes.

    Attributes
    ----------
    level : int
        ``OK``, ``WARN``, ``ERROR`` or ``STALE``.
    message : str
        One line a user can act on.
    values : mapping
        Ordered key/value pairs (figures, counters).

    """

    level: int
    message: str
    values: Mapping[str, Any]


class NodeDiagnostics:
    """
    Publish one ``DiagnosticStatus`` per node on ``diagnostics`` at a fixed rate.

    The publication timer runs on the node clock (simulated time with ``use_sim_time``), and a
    second timer at the same rate on the steady clock checks that the node clock advances.
    When it has not for ``clock_timeout_s`` of wall time (``/clock`` stopped: the plant that
    publishes it died, or never came), no node-clock timer fires any more (watchdogs
    included), so the steady timer publishes instead: ERROR ``clock stopped (no /clock for
    N s): <the node's last status>``, one log line when it stops and one when it runs again.

    Parameters
    ----------
    node : rclpy.node.Node
        The owning node (its clock stamps the array; its name names the status).
    task : str
        What the status is about (``'plant'``, ``'controller'``); the status name is
        ``'<fully qualified node name>: <task>'``.
    collect : callable
        Returns the current :class:`Status`; called on every publication.
    rate_hz : float
        Publication rate [Hz].
    topic : str
        Relative topic name (default ``'diagnostics'``, so a namespace groups a robot).
    clock_timeout_s : float, optional
        Wall time without the node clock advancing that counts as a stopped clock [s]
        (default: 3 publication periods, at least 2 s).

    """

    def __init__(self, node: Node, task: str, collect: Callable[[], Status],
                 rate_hz: float = 1.0, topic: str = 'diagnostics',
                 clock_timeout_s: float | None = None) -> None:
        self._node = node
        self._collect = collect
        self.name = f'{node.get_fully_qualified_name()}: {task}'
        self._hardware_id = node.get_namespace().strip('/') or 'sphere_robot'
        self.publisher = node.create_publisher(DiagnosticArray, topic, DIAGNOSTICS_QOS)
        self._timer = node.create_timer(1.0 / rate_hz, self.publish)
        self.clock_timeout_s = (max(2.0, 3.0 / rate_hz) if clock_timeout_s is None
                                else float(clock_timeout_s))
        self._steady = Clock(clock_type=ClockType.STEADY_TIME)
        self._clock_ns = node.get_clock().now().nanoseconds
        self._advanced_wall_ns = self._steady.now().nanoseconds
        self.clock_stopped = False
        self._watch = node.create_timer(1.0 / rate_hz, self._on_steady, clock=self._steady)

    def _on_steady(self) -> None:
        """Check that the node clock advances; publish on wall time while it does not."""
        now_ns = self._node.get_clock().now().nanoseconds
        wall_ns = self._steady.now().nanoseconds
        if now_ns != self._clock_ns:
            self._clock_ns, self._advanced_wall_ns = now_ns, wall_ns
            if self.clock_stopped:
                self.clock_stopped = False
                self._node.get_logger().info('clock running again')
            return
        stopped_s = (wall_ns - self._advanced_wall_ns) / _NS
        if stopped_s < self.clock_timeout_s:
            return
        if not self.clock_stopped:
            self.clock_stopped = True
            self._node.get_logger().error(
                f'clock stopped: no /clock for {stopped_s:.1f} s (is the plant alive?); '
                'reporting on wall time')
        status = self._collect()
        self.publish(Status(ERROR, f'clock stopped (no /clock for {stopped_s:.1f} s): '
                                   f'{status.message}', status.values))

    def publish(self, status: Status | None = None) -> DiagnosticArray:
        """Collect (unless given) and publish the status now; return the message."""
        if status is None:
            status = self._collect()
        msg = array_to_msg(self._node.get_clock().now().to_msg(),
                           [status_to_msg(self.name, status.level, status.message,
                                          status.values, self._hardware_id)])
        self.publisher.publish(msg)
        return msg

    def destroy(self) -> None:
        """Destroy the timers and publisher (the node's ``destroy_node`` also does)."""
        self._node.destroy_timer(self._timer)
        self._node.destroy_timer(self._watch)
        self._node.destroy_publisher(self.publisher)
