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
Benchmark of the MCAP recorder: cost per message, dropped messages at full rates, bag size.

Run: ``python bench/bench_recorder.py --duration 600`` (``--help`` for options). Prints
figures; not a pass/fail test. Two parts:

1. Writer micro-benchmark: :meth:`BagWriter.write` per message for the stack's 200 Hz
   messages (odom, joint_states, effort_cmd), for each chunk compression.
2. Live run: the installed ``mcap_recorder`` executable records a publisher process that
   sends the stack's topics at their full rates (odom, joint_states, effort_cmd, /clock at
   200 Hz; markers at 20 Hz; diagnostics from 4 nodes at 1 Hz; the latched plans once) for
   ``--duration`` seconds. Reported: messages published vs recorded per topic (drops), the
   recorder's CPU time per message (its whole process: DDS receive, executor, write), and the
   bag size per minute.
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

import numpy as np

_RATES = {'odom': 200.0, 'joint_states': 200.0, 'effort_cmd': 200.0, '/clock': 200.0,
          'markers': 20.0, 'diagnostics': 4.0}


def _messages():
    """One realistic message per stack topic, built with the stack's own adapters."""
    from builtin_interfaces.msg import Time
    from diagnostic_msgs.msg import DiagnosticArray, DiagnosticStatus, KeyValue
    from ros_sphere_robot.adapters.markers import markers_from_state
    from ros_sphere_robot.adapters.state import (effort_to_msg, joint_state_from_state,
                                                 odometry_from_state)
    from ros_sphere_robot.core.model import SphereParams, SphereState
    from rosgraph_msgs.msg import Clock

    params = SphereParams()
    state = SphereState.at_rest(0.3, -0.2, np.array([0.0, 0.0, 0.0, 1.0]))
    stamp = Time(sec=1, nanosec=234_567_890)
    diag = DiagnosticArray(status=[DiagnosticStatus(
        name='/robot1/fat_controller: controller', message='tracking',
        values=[KeyValue(key=f'k{i}', value=f'{i * 0.1:.6g}') for i in range(12)])])
    return {'odom': odometry_from_state(state, stamp, params.shell_radius),
            'joint_states': joint_state_from_state(state, [0.1, -0.2], stamp),
            'effort_cmd': effort_to_msg([0.1, -0.2]), '/clock': Clock(clock=stamp),
            'markers': markers_from_state(state, params, stamp), 'diagnostics': diag}


def bench_writer(n):
    """Time BagWriter.write per message for each compression; print us/message."""
    from rclpy.serialization import serialize_message
    from ros_sphere_robot import bag as rec

    msgs = _messages()
    types = {'odom': 'nav_msgs/msg/Odometry', 'joint_states': 'sensor_msgs/msg/JointState',
             'effort_cmd': 'std_msgs/msg/Float64MultiArray'}
    data = {k: serialize_message(msgs[k]) for k in types}
    print('BagWriter.write per message (odom/joint_states/effort_cmd interleaved):')
    for compression in ('none', 'zstd', 'lz4'):
        with tempfile.TemporaryDirectory() as tmp:
            w = rec.BagWriter(Path(tmp) / 'b', rec.BagWriterOptions(compression=compression))
            ids = [(w.add_topic(f'/robot1/{k}', t), data[k]) for k, t in types.items()]
            t_start = time.perf_counter()
            for i in range(n):
                cid, payload = ids[i % 3]
                w.write(cid, payload, 1_000_000_000 + i * 1_666_667)
                if i % 300 == 0:
                    w.flush_if_due(i * 1_666_667)
            t_write = time.perf_counter() - t_start
            info = w.close()
            size = info.files[0].stat().st_size
        print(f'  {compression:5s}: {t_write / n * 1e6:6.2f} us/message '
              f'(chunk close and flush amortised), {size / n:6.1f} B/message on disk')


def _publisher(duration, ns, depth):
    """Publish the stack's topics at full rate (own process); print START and DONE <json>."""
    import rclpy
    from rclpy.qos import DurabilityPolicy, QoSProfile, ReliabilityPolicy
    from ros_sphere_robot.adapters.paths import xy_to_path

    rclpy.init()
    node = rclpy.create_node('bench_stack', namespace=ns)
    msgs = _messages()
    stream = QoSProfile(depth=depth, reliability=ReliabilityPolicy.RELIABLE)
    latched = QoSProfile(depth=1, reliability=ReliabilityPolicy.RELIABLE,
                         durability=DurabilityPolicy.TRANSIENT_LOCAL)
    pubs = {k: node.create_publisher(type(m), k, stream) for k, m in msgs.items()}
    path = xy_to_path([[0.0, 0.0], [1.0, 0.0], [1.0, 1.0]], 'odom', 0)
    plan_pub = node.create_publisher(type(path), 'contact_path', latched)
    plan_pub.publish(path)
    end = time.monotonic() + 60.0
    while time.monotonic() < end and not all(p.get_subscription_count() for p in
                                             pubs.values()):
        rclpy.spin_once(node, timeout_sec=0.05)
    time.sleep(1.0)
    print('START', flush=True)
    sent = dict.fromkeys(msgs, 0)
    tick = [0]

    def on_tick():
        k = tick[0]
        for name in ('odom', 'joint_states', 'effort_cmd', '/clock'):
            pubs[name].publish(msgs[name])
            sent[name] += 1
        if k % 10 == 0:
            pubs['markers'].publish(msgs['markers'])
            sent['markers'] += 1
        if k % 200 == 0:
            for _ in range(4):
                pubs['diagnostics'].publish(msgs['diagnostics'])
                sent['diagnostics'] += 1
        tick[0] += 1

    node.create_timer(0.005, on_tick)
    stop = time.monotonic() + duration
    while time.monotonic() < stop:
        rclpy.spin_once(node, timeout_sec=0.05)
    time.sleep(0.5)
    print('DONE ' + json.dumps(sent), flush=True)
    node.destroy_node()
    rclpy.try_shutdown()


def _cpu_s(pid):
    with open(f'/proc/{pid}/stat') as f:
        fields = f.read().rsplit(')', 1)[1].split()
    return (int(fields[11]) + int(fields[12])) / os.sysconf('SC_CLK_TCK')


def bench_live(duration, keep, depth):
    """Record the publisher process with the installed recorder; print drops, cost, size."""
    from ament_index_python.packages import get_package_prefix
    from ros_sphere_robot import bag as rec

    os.environ.setdefault('ROS_DOMAIN_ID', str(1 + os.getpid() % 100))
    os.environ.setdefault('ROS_AUTOMATIC_DISCOVERY_RANGE', 'LOCALHOST')
    ns = f'/bench{os.getpid()}'
    exe = Path(get_package_prefix('ros_sphere_robot')) / 'lib' / 'ros_sphere_robot' / \
        'mcap_recorder'
    tmp = Path(keep) if keep else Path(tempfile.mkdtemp(prefix='bench_recorder_'))
    bag = tmp / 'bench'
    rec_proc = subprocess.Popen([str(exe), '-o', str(bag), '--ros-args', '-r', f'__ns:={ns}'],
                                stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL)
    pub = subprocess.Popen([sys.executable, __file__, '--publisher', str(duration), ns,
                            str(depth)],
                           stdout=subprocess.PIPE, text=True)
    try:
        line = pub.stdout.readline()
        if not line.startswith('START'):
            raise RuntimeError('the publisher did not start')
        cpu0, t0 = _cpu_s(rec_proc.pid), time.monotonic()
        line = pub.stdout.readline()
        cpu1, t1 = _cpu_s(rec_proc.pid), time.monotonic()
        sent = json.loads(line.split(' ', 1)[1])
        pub.wait(timeout=60)
        rec_proc.send_signal(signal.SIGINT)
        rec_proc.wait(timeout=60)
    finally:
        for p in (pub, rec_proc):
            if p.poll() is None:
                p.kill()
                p.wait()
    info = rec.read_bag_info(bag)
    print(f'Live run: {duration:.0f} s at the full stack rates (publisher depth {depth}; '
          f'recorder: default settings, chunk 256 KiB, flush 0.5 s, zstd)')
    got = {}
    for t in info.topics:
        rel = t.name if t.name == '/clock' else t.name.rsplit('/', 1)[-1]
        got[rel] = t.message_count
    total_sent = sum(sent.values())
    total_got = 0
    for name, n_sent in sent.items():
        n_got = got.get(name, 0)
        # The recorder may see a message or two sent before START (after matching).
        total_got += min(n_got, n_sent)
        print(f'  {name:13s} sent {n_sent:8d}  recorded {n_got:8d}  dropped '
              f'{max(n_sent - n_got, 0):6d}')
    print(f'  dropped in total: {total_sent - total_got} of {total_sent}')
    size = info.files[0].stat().st_size
    print(f'  recorder CPU: {(cpu1 - cpu0) / max(total_got, 1) * 1e6:.1f} us/message '
          f'({(cpu1 - cpu0) / (t1 - t0) * 100:.1f} % of one core at '
          f'{total_got / (t1 - t0):.0f} messages/s)')
    print(f'  bag size: {size / 1e6:.2f} MB, {size / 1e6 / (info.duration_ns * 1e-9) * 60:.2f} '
          f'MB per minute')
    if not keep:
        for f in bag.iterdir():
            f.unlink()
        bag.rmdir()
        tmp.rmdir()


def main(argv=None):
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[1])
    parser.add_argument('--duration', type=float, default=600.0,
                        help='live run length [s] (default 600 = 10 min)')
    parser.add_argument('--writes', type=int, default=200_000,
                        help='messages of the writer micro-benchmark (default 200000)')
    parser.add_argument('--keep', help='keep the live bag in this directory')
    parser.add_argument('--depth', type=int, default=20,
                        help='publisher history depth (default 20, as STATE_QOS)')
    parser.add_argument('--publisher', nargs=3, help=argparse.SUPPRESS)
    args = parser.parse_args(argv)
    if args.publisher:
        _publisher(float(args.publisher[0]), args.publisher[1], int(args.publisher[2]))
        return 0
    bench_writer(args.writes)
    bench_live(args.duration, args.keep, args.depth)
    return 0


if __name__ == '__main__':
    raise SystemExit(main())
