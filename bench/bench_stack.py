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
Rates, period jitter, state-to-command latency and CPU of plant_sim + fat_controller.

Starts the installed ``plant_sim`` and ``fat_controller`` executables as separate processes
(own namespace, own ``ROS_DOMAIN_ID``, localhost discovery), lets them run closed loop
(holding the robot at rest) and measures for ``--duration`` seconds:

* achieved rate and period error |period - 1/rate| (p50 / p99 / max) and the longest gap (in
  periods) of ``odom`` and ``effort_cmd``, from their arrival times at a probe process (this
  includes the transport jitter a consumer sees), and of the nodes' own timers (their
  diagnostics, last 10 s);
* the controller's state-to-command latency (p50 / p99 / max): the time from the stamp of the
  state it used to the publication of the command computed from it, as the controller measures
  it on the shared clock (diagnostics, last 10 s); and its compute time per tick;
* CPU per process (user + system time over the window, % of one core).

Goals (issue 6): 200 Hz with p99 period error <= 1 ms and no gap over 3 periods;
state->command p99 <= 1 ms. The script prints figures; it is not a pass/fail test.

Usage::

    . scripts/env.sh
    python bench/bench_stack.py --duration 60                   # compute on every state
    python bench/bench_stack.py --duration 60 --trigger timer   # the controller's timer
    python bench/bench_stack.py --duration 60 --sim-time        # plant drives /clock
    python bench/bench_stack.py --duration 60 --sim-time --lockstep
"""

import argparse
import json
import os
from pathlib import Path
import signal
import subprocess
import sys
import tempfile
import time

from ament_index_python.packages import get_package_prefix
from diagnostic_msgs.msg import DiagnosticArray
from nav_msgs.msg import Odometry
import numpy as np
import rclpy
from rclpy.executors import SingleThreadedExecutor
from rclpy.node import Node

from ros_sphere_robot.adapters.diagnostics import values_from_status
from ros_sphere_robot.adapters.qos import COMMAND_QOS, DIAGNOSTICS_QOS, STATE_QOS

from std_msgs.msg import Float64MultiArray

PKG = 'ros_sphere_robot'
RATE_HZ = 200.0


def _cpu_seconds(pid):
    """Return user + system CPU seconds of a process (from /proc)."""
    fields = Path(f'/proc/{pid}/stat').read_text().rsplit(')', 1)[1].split()
    return (int(fields[11]) + int(fields[12])) / os.sysconf('SC_CLK_TCK')


def _period_figures(times, rate_hz):
    """Return rate, period-error percentiles and the longest gap of arrival times [s]."""
    t = np.asarray(times, dtype=float)
    if t.size < 3:
        return {'count': int(t.size)}
    periods = np.diff(t)
    err = np.abs(periods - 1.0 / rate_hz)
    return {'count': int(t.size),
            'rate_hz': (t.size - 1) / (t[-1] - t[0]),
            'period_error_p50_ms': float(np.percentile(err, 50)) * 1e3,
            'period_error_p99_ms': float(np.percentile(err, 99)) * 1e3,
            'period_error_max_ms': float(err.max()) * 1e3,
            'max_gap_periods': float(periods.max() * rate_hz),
            'gaps_over_3_periods': int(np.sum(periods > 3.0 / rate_hz))}


def _start(exe, ns, ros_args, log_dir):
    path = Path(get_package_prefix(PKG)) / 'lib' / PKG / exe
    log = open(Path(log_dir) / f'{exe}.log', 'wb')  # noqa: SIM115 (closed with the process)
    proc = subprocess.Popen([str(path), '--ros-args', '-r', f'__ns:={ns}', *ros_args],
                            stdout=log, stderr=subprocess.STDOUT)
    proc.log_path = log.name
    log.close()
    return proc


def _tail(proc, n=2000):
    return Path(proc.log_path).read_text(errors='replace')[-n:]


def _stop(procs):
    for p in procs:
        if p.poll() is None:
            p.send_signal(signal.SIGINT)
    for p in procs:
        try:
            p.wait(timeout=10)
        except subprocess.TimeoutExpired:
            p.kill()
            p.wait()


def run(duration, trigger, sim_time, warmup, start_timeout=180.0, lockstep=False):
    """Run the stack and return the measured figures as a dict."""
    ns = f'/bench_{os.getpid()}'
    plant_args = ['-p', 'diagnostics_rate_hz:=1.0']
    ctrl_args = ['-p', 'diagnostics_rate_hz:=1.0']
    if sim_time:
        plant_args += ['-p', 'publish_clock:=true', '-p', f'lockstep:={str(lockstep).lower()}']
        ctrl_args += ['-p', 'use_sim_time:=true']
    ctrl_args += ['-p', f'trigger_on_state:={"true" if trigger == "state" else "false"}']
    log_dir = tempfile.mkdtemp(prefix='bench_stack_')
    plant = _start('plant_sim', ns, plant_args, log_dir)
    ctrl = _start('fat_controller', ns, ctrl_args, log_dir)
    procs = [plant, ctrl]
    rclpy.init()
    node = Node('bench_probe', namespace=ns)
    odom_t, cmd_t, diag = [], [], {}
    node.create_subscription(Odometry, 'odom', lambda m: odom_t.append(time.monotonic()),
                             STATE_QOS)
    node.create_subscription(Float64MultiArray, 'effort_cmd',
                             lambda m: cmd_t.append(time.monotonic()), COMMAND_QOS)

    def on_diag(msg):
        for st in msg.status:
            name = st.name.split(':')[0].rsplit('/', 1)[-1]
            diag[name] = (st.level[0], st.message, values_from_status(st))

    node.create_subscription(DiagnosticArray, 'diagnostics', on_diag, DIAGNOSTICS_QOS)
    executor = SingleThreadedExecutor()
    executor.add_node(node)
    try:
        deadline = time.monotonic() + start_timeout
        while (len(odom_t) < 100 or len(cmd_t) < 100) and time.monotonic() < deadline:
            if any(p.poll() is not None for p in procs):
                raise RuntimeError('a node exited:\n' + '\n'.join(_tail(p) for p in procs))
            executor.spin_once(timeout_sec=0.05)
        if len(odom_t) < 100 or len(cmd_t) < 100:
            raise RuntimeError(f'the nodes did not start publishing within {start_timeout:g} s '
                               f'(odom {len(odom_t)}, effort_cmd {len(cmd_t)}):\n'
                               + '\n'.join(_tail(p) for p in procs))
        end = time.monotonic() + warmup
        while time.monotonic() < end:
            executor.spin_once(timeout_sec=0.05)
        odom_t.clear()
        cmd_t.clear()
        named = (('plant_sim', plant), ('fat_controller', ctrl))
        cpu0 = {name: _cpu_seconds(p.pid) for name, p in named}
        probe0 = time.process_time()
        t0 = time.monotonic()
        end = t0 + duration
        while time.monotonic() < end:
            executor.spin_once(timeout_sec=0.05)
        wall = time.monotonic() - t0
        cpu = {name: 100.0 * (_cpu_seconds(p.pid) - cpu0[name]) / wall for name, p in named}
        cpu['bench_probe'] = 100.0 * (time.process_time() - probe0) / wall
    finally:
        executor.shutdown()
        node.destroy_node()
        rclpy.try_shutdown()
        _stop(procs)
    return {'duration_s': wall, 'trigger': trigger, 'sim_time': sim_time,
            'odom_arrivals': _period_figures(odom_t, RATE_HZ),
            'effort_cmd_arrivals': _period_figures(cmd_t, RATE_HZ),
            'cpu_percent_of_one_core': cpu,
            'diagnostics': {k: {'level': v[0], 'message': v[1], **v[2]}
                            for k, v in diag.items()}}


def _report(fig):
    print(f"\n== plant_sim + fat_controller, {fig['duration_s']:.0f} s, trigger={fig['trigger']}, "
          f"sim_time={fig['sim_time']}, {os.cpu_count()} cores ==")
    for name in ('odom_arrivals', 'effort_cmd_arrivals'):
        f = fig[name]
        if 'rate_hz' not in f:
            print(f'{name}: only {f["count"]} messages')
            continue
        print(f"{name:20s} {f['rate_hz']:8.2f} Hz  period error p50 {f['period_error_p50_ms']:.3f}"
              f" / p99 {f['period_error_p99_ms']:.3f} / max {f['period_error_max_ms']:.3f} ms,"
              f" longest gap {f['max_gap_periods']:.2f} periods"
              f" ({f['gaps_over_3_periods']} gaps > 3 periods)")
    d = fig['diagnostics']
    p = d.get('plant_sim', {})
    c = d.get('fat_controller', {})
    if p:
        print(f"plant timer (node)   {p.get('tick_rate_hz')} Hz  period error p50 "
              f"{p.get('tick_period_error_p50_ms')} / p99 {p.get('tick_period_error_p99_ms')} / "
              f"max {p.get('tick_period_error_max_ms')} ms, gap {p.get('tick_max_gap_periods')}"
              f" periods; integration {p.get('integration_rate_hz')} Hz; tick compute p50 "
              f"{p.get('tick_compute_p50_ms')} / p99 {p.get('tick_compute_p99_ms')} ms")
    if c:
        print(f"controller (node)    {c.get('control_rate_hz')} Hz  period error p50 "
              f"{c.get('control_period_error_p50_ms')} / p99 "
              f"{c.get('control_period_error_p99_ms')} / max "
              f"{c.get('control_period_error_max_ms')} ms, gap {c.get('control_max_gap_periods')}"
              ' periods')
        print(f"state->command       p50 {c.get('state_to_command_p50_ms')} / p99 "
              f"{c.get('state_to_command_p99_ms')} / max {c.get('state_to_command_max_ms')} ms"
              ' (state stamp -> command publication)')
        print(f"receipt->command     p50 {c.get('receipt_to_command_p50_ms')} / p99 "
              f"{c.get('receipt_to_command_p99_ms')} ms (arrival at the controller -> "
              f"publication); compute p50 {c.get('compute_p50_ms')} / p99 "
              f"{c.get('compute_p99_ms')} ms")
        print(f"controller status    {c.get('message')}; position error "
              f"{c.get('position_error_m')} m")
    cpu = fig['cpu_percent_of_one_core']
    print('CPU (% of one core)  ' + ', '.join(f'{k} {v:.1f}' for k, v in cpu.items()))


def main(argv=None):
    """Run the benchmark and print its figures."""
    parser = argparse.ArgumentParser(description=__doc__.split('\n\n')[1],
                                     formatter_class=argparse.RawDescriptionHelpFormatter)
    parser.add_argument('--duration', type=float, default=60.0, help='seconds measured')
    parser.add_argument('--warmup', type=float, default=3.0,
                        help='seconds run before measuring')
    parser.add_argument('--trigger', choices=('timer', 'state'), default='state',
                        help='controller trigger: every joint_states (the default of the node) '
                             'or its 200 Hz timer')
    parser.add_argument('--sim-time', action='store_true',
                        help='plant publishes /clock, controller uses sim time')
    parser.add_argument('--lockstep', action='store_true',
                        help='with --sim-time: each plant step waits for the command')
    parser.add_argument('--start-timeout', type=float, default=180.0,
                        help='seconds allowed for the nodes to start (a cold numba cache '
                             'compiles for a while)')
    parser.add_argument('--json', type=Path, help='also write the figures to this file')
    args = parser.parse_args(argv)
    os.environ.setdefault('ROS_DOMAIN_ID', str(1 + (os.getpid() + 50) % 100))
    os.environ.setdefault('ROS_AUTOMATIC_DISCOVERY_RANGE', 'LOCALHOST')
    fig = run(args.duration, args.trigger, args.sim_time, args.warmup, args.start_timeout,
              args.lockstep)
    _report(fig)
    if args.json:
        args.json.write_text(json.dumps(fig, indent=2))
    return 0


if __name__ == '__main__':
    sys.exit(main())
