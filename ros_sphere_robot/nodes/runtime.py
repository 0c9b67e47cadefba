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
How every executable of the stack runs its node: ``main``, spinning, signals, scheduling.

* :func:`run_node` is the body of every executable's ``main``: ``--help`` (argparse, after the
  ROS arguments are removed), one BLAS thread (:func:`limit_blas_threads`), ``rclpy.init``,
  :func:`spin` on the events executor, Ctrl-C and external shutdown, clean teardown.
* :func:`spin` runs a node on ``rclpy.experimental.EventsExecutor``: on these 2-core machines
  CPU per message is the budget, and the events executor takes a 200 Hz message for about a
  third of what ``rclpy.spin``'s wait-set executor costs (docs/operation.md, "CPU budget").
  Its subscription callbacks take the message only (rclpy 7.1.6 raises ``SystemError`` for a
  ``(msg, info)`` callback), and its ``spin()`` never returns on shutdown in 7.1.6, so the
  loop here spins in bounded slices.
* :func:`stop_on_signals` turns SIGINT / SIGTERM into a :class:`StopRequest` that
  :func:`spin` polls; :func:`report_fault` logs a peer's fault as ERROR, or as INFO once the
  process was asked to stop (a whole stack stopping is no fault).
* :func:`request_realtime` gives a loop node on the wall clock ``SCHED_FIFO`` priority
  (``nodes.realtime``), or one WARN saying why not.
"""

from __future__ import annotations

import argparse
import atexit
import gc
import signal
import sys
from typing import Callable, Sequence

import rclpy
from rclpy.executors import ExternalShutdownException
from rclpy.experimental import EventsExecutor
import rclpy.logging
from rclpy.node import Node
from rclpy.signals import SignalHandlerOptions
from rclpy.task import Future
from rclpy.utilities import remove_ros_args

from ros_sphere_robot.core.kernel_cache import cache_dir, kernels_cached
from ros_sphere_robot.nodes.realtime import request_fifo, SchedulingOutcome

from threadpoolctl import ThreadpoolController

__all__ = ['run_node', 'spin', 'limit_blas_threads', 'StopRequest', 'stop_on_signals',
           'report_fault', 'request_realtime']


def limit_blas_threads(n: int = 1) -> list[str]:
    """
    Limit every loaded BLAS library (numpy's and scipy's each have one) to ``n`` threads.

    A node does small linear algebra (3x3 ``expm``, 5x5 solves) at 200 Hz next to other
    processes on few cores; OpenBLAS's worker threads then only contend: measured here on
    2 shared cores, a 3x3 ``scipy.linalg.expm`` took 18 ms with the default threads and
    0.1 ms with one. ``OPENBLAS_NUM_THREADS=1`` in the environment does the same before start.
    ``threadpoolctl`` finds the BLAS libraries loaded in the process (OpenBLAS, MKL, BLIS,
    FlexiBLAS) and calls each one's own thread setter; only libraries already loaded are
    limited, so call it after numpy and scipy are imported.

    Parameters
    ----------
    n : int
        Threads each library may use, >= 1.

    Returns
    -------
    list of str
        The paths of the libraries that were limited, sorted (empty without a BLAS loaded).

    """
    blas = ThreadpoolController().select(user_api='blas')
    blas.limit(limits=int(n))
    return sorted(lib['filepath'] for lib in blas.info())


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
