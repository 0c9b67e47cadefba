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
Shutdown that is clean every time (issue 14): SIGINT, a repeated SIGINT, SIGTERM, SIGKILL.

Every executable runs as its own process (installed executable, installed config, the stack's
environment), in a namespace of its own. A clean signal must end it with exit code 0, with
no traceback and no error line in its output, and promptly: the shutdown path waits on no
timer and spends no seconds in the interpreter's finalization. How promptly is a speed, which
a test on a loaded machine cannot assert (the house rule): bench/bench_shutdown.py measures
the 2 s requirement; this asserts only that no stop hangs (``HANG_S``) and prints each time.

The recorder gets 20 seeded trials, a few at a time, each with its own 200 Hz stream from this
process: a signal kind (SIGINT, SIGINT twice, SIGTERM, SIGKILL, five trials each, shuffled) at
a random moment 0.2-2 s after it is recording: its bag's metadata.yaml (rewritten at each
flush) counts the latched message and the stream. That the publishers count its subscription
is not enough: on the loaded machine one recorder received nothing for 1.7 s after that, then
the whole stream at once, and the latched message not before its stop (reliable delivery
catching up late; nothing was lost from the stream). Every bag is then read back by
``rosbags`` and by ``mcap``, and its metadata.yaml compared with what they read. A SIGKILLed
bag is first opened the way a user opens it (``open_bag``, ``bag_report``, ``mcap_player``,
in turn), which must recover it and say so in one line.
"""

from collections import Counter
import os
import random
import re
import signal
import sys
import time

from mcap.reader import make_reader
from nav_msgs.msg import Odometry, Path as PathMsg
import pytest
from rclpy.qos import DurabilityPolicy, HistoryPolicy, QoSProfile, ReliabilityPolicy
from rclpy.serialization import serialize_message

from ros_sphere_robot import bag as rec
from ros_sphere_robot.tools.run_stack import config_path, executable_path, WatchedProcess

from rosbags.rosbag2 import Reader
from rosbags.typesys import get_typestore, Stores

pytestmark = pytest.mark.integration
NS = f'/sd{os.getpid()}'
SEED = 1402
#: A stop that waits on nothing ends within this even on a starved machine [s]. The
#: requirement, 2 s, is a speed: bench/bench_shutdown.py measures it (0.2-0.9 s here, loaded).
HANG_S = 15.0
STACK = ('plant_sim', 'fat_controller', 'trajectory_generator', 'path_input')
KINDS = ('SIGINT', 'SIGINT twice', 'SIGTERM')
#: What no clean stop may print: a traceback, an rclpy error, run_node's shutdown-race line,
#: an ERROR log line, a Fast DDS error, the recorder losing its last queued messages.
NOISE = re.compile(r'Traceback|RCLError|Exception|stopped during shutdown|\[ERROR\]|Error\]'
                   r'|were lost')
STORE = get_typestore(Stores.ROS2_JAZZY)
STREAM = QoSProfile(history=HistoryPolicy.KEEP_LAST, depth=10000,
                    reliability=ReliabilityPolicy.RELIABLE)
LATCHED = QoSProfile(history=HistoryPolicy.KEEP_LAST, depth=1,
                     reliability=ReliabilityPolicy.RELIABLE,
                     durability=DurabilityPolicy.TRANSIENT_LOCAL)
TRIALS = 20
BATCH = 4                     # recorder trials at a time (keeps the file within its budget)


#: One executable as a process (own session), its output read line by line.
_Proc = WatchedProcess


def _node_args(exe):
    cmd = [str(executable_path(exe))]
    return cmd, ([] if not config_path(exe).is_file()
                 else ['--params-file', str(config_path(exe))])


def _start_node(exe, ns):
    cmd, params = _node_args(exe)
    cmd += ['--ros-args', '-r', f'__ns:={ns}', *params]
    if exe in ('plant_sim', 'fat_controller'):
        # Time-shared, as on most machines: the SCHED_FIFO path is not what is tested here.
        cmd += ['-p', 'realtime_priority:=0']
    return _Proc(cmd)


def _plan(kind, at, gap_s):
    """Return the signals of one kind of stop as (time, signal); a repeat ``gap_s`` later."""
    if kind == 'SIGINT twice':
        return [(at, signal.SIGINT), (at + gap_s, signal.SIGINT)]
    return [(at, {'SIGINT': signal.SIGINT, 'SIGTERM': signal.SIGTERM,
                  'SIGKILL': signal.SIGKILL}[kind])]


def _signal_as_planned(proc, kind, rng, earliest_s):
    """Send ``kind`` at a random moment (a repeat at a random gap); wait for the exit."""
    for at, sig in _plan(kind, time.monotonic() + earliest_s + rng.uniform(0.0, 0.5),
                         rng.uniform(0.01, 0.5)):
        if proc.wait_exit(at - time.monotonic()):
            break
        proc.signal(sig)
    proc.wait_exit(30.0)


def _assert_clean(proc, what):
    out = proc.output()
    assert proc.popen.returncode == 0, f'{what}: exit code {proc.popen.returncode}\n{out}'
    assert proc.stop_s <= HANG_S, f'{what}: took {proc.stop_s:.2f} s to exit\n{out}'
    noise = [line for line in out.splitlines() if NOISE.search(line)]
    assert not noise, f'{what}: error noise in its output:\n' + '\n'.join(noise)


# --------------------------------------------------------------------------- stack nodes
@pytest.fixture(scope='module')
def stack_nodes():
    """Each stack executable three times (once per clean signal), all started together."""
    procs = {(exe, kind): _start_node(exe, f'{NS}_{exe}_{k}')
             for exe in STACK for k, kind in enumerate(KINDS)}
    try:
        # Each node logs its start as the last thing its constructor does, then spins.
        end = time.monotonic() + 180.0
        pending = dict(procs)
        while pending and time.monotonic() < end and not any(p.poll() for p in pending.values()):
            for (exe, kind), proc in list(pending.items()):
                ns = f'{NS}_{exe}_{KINDS.index(kind)}'
                if proc.logged(re.escape(f'[{ns[1:]}.{exe}]:')):
                    del pending[(exe, kind)]
            time.sleep(0.05)
        assert not pending, 'not up: ' + ''.join(
            f'\n--- {k} ---\n{p.output()[-2000:]}' for k, p in pending.items())
        yield procs
    finally:
        for proc in procs.values():
            proc.kill()


@pytest.mark.parametrize('kind', KINDS)
@pytest.mark.parametrize('exe', STACK)
def test_a_clean_signal_stops_a_node_at_once_and_quietly(stack_nodes, exe, kind):
    proc = stack_nodes[(exe, kind)]
    assert not proc.poll(), f'{exe} died before the signal:\n{proc.output()}'
    # Anywhere in its loop, not just after a start.
    _signal_as_planned(proc, kind, random.Random(f'{SEED}-{exe}-{kind}'), 0.0)
    proc.kill()
    print(f'shutdown {exe:22s} {kind:13s} {proc.stop_s:.3f} s', file=sys.stderr)
    _assert_clean(proc, f'{exe} after {kind}')


@pytest.mark.parametrize('kind', ['SIGINT', 'SIGTERM'])
def test_the_whole_stack_stopped_at_once_exits_quietly(tmp_path, kind):
    """
    Ctrl-C in ``ros2 launch``: every process of one stack gets the signal at once.

    They stop in any order, so the plant can see its controller go silent (and the controller
    its state) before it has stopped itself: that is the shutdown, not a fault, and must not
    print an ERROR (``nodes.runtime.report_fault``; seen with the real ``ros2 launch``).
    """
    ns = f'{NS}_all_{kind}'
    procs = [_start_node(exe, ns) for exe in STACK]
    procs.append(_Proc([str(executable_path('mcap_recorder')), '-d', str(tmp_path / 'bags'),
                        '--ros-args', '-r', f'__ns:={ns}']))
    try:
        end = time.monotonic() + 180.0
        while not (all(p.logged(r' ready[:\s]') for p in procs)
                   and procs[1].logged('state received: controlling')):
            assert time.monotonic() < end and not any(p.poll() for p in procs), \
                'stack not up:' + ''.join(f'\n{p.output()[-1500:]}' for p in procs)
            time.sleep(0.05)
        time.sleep(random.Random(f'{SEED}-all-{kind}').uniform(0.5, 1.5))
        for p in procs:
            p.signal(signal.SIGINT if kind == 'SIGINT' else signal.SIGTERM)
        for p in procs:
            p.wait_exit(30.0)
    finally:
        for p in procs:
            p.kill()
    for p in procs:
        _assert_clean(p, f'{p.popen.args[0].rsplit("/", 1)[-1]} in the stack after {kind}')


@pytest.mark.parametrize('kind', KINDS)
def test_a_clean_signal_stops_the_player_quietly(tmp_path, kind):
    """mcap_player, looping over a bag, stops between two messages and exits 0."""
    writer = rec.BagWriter(tmp_path / 'bag')
    channel = writer.add_topic(f'{NS}_play/odom', 'nav_msgs/msg/Odometry', [rec.QosProfile()])
    for i in range(200):
        writer.write(channel, serialize_message(_odom(i)), 1_000_000_000 + i * 5_000_000)
    writer.close()
    proc = _Proc([str(executable_path('mcap_player')), str(tmp_path / 'bag'), '--loop',
                  '--remap', f'{NS}_play', f'{NS}_play_{KINDS.index(kind)}'])
    try:
        end = time.monotonic() + 120.0
        while not proc.logged(r'mcap_player ready') and time.monotonic() < end \
                and not proc.poll():
            time.sleep(0.05)
        assert proc.logged(r'mcap_player ready'), proc.output()
        _signal_as_planned(proc, kind, random.Random(f'{SEED}-player-{kind}'), 0.1)
    finally:
        proc.kill()
    print(f'shutdown {"mcap_player":22s} {kind:13s} {proc.stop_s:.3f} s', file=sys.stderr)
    _assert_clean(proc, f'mcap_player after {kind}')


# --------------------------------------------------------------------------- recorder
def _odom(i):
    msg = Odometry()
    msg.header.stamp.sec = i              # the stream index, read back from the bag
    msg.header.frame_id, msg.child_frame_id = 'odom', 'base_link'
    msg.pose.pose.orientation.w = 1.0
    return msg


class _Trial:
    """One recorder process, its stream and its planned stop."""

    def __init__(self, index, kind, moment_s, gap_s, node, base):
        self.index, self.kind, self.moment_s, self.gap_s = index, kind, moment_s, gap_s
        self.ns = f'{NS}_rec{index}'
        self.bag = base / f'bag{index}'
        self.odom = node.create_publisher(Odometry, f'{self.ns}/odom', STREAM)
        self.latched = node.create_publisher(PathMsg, f'{self.ns}/contact_path', LATCHED)
        self.latched.publish(PathMsg())   # before the recorder starts
        self.sent = 0
        self.recording_at = None
        self.signals = []
        self._looked = 0.0
        cmd, _ = _node_args('mcap_recorder')
        self.proc = _Proc(cmd + ['-o', str(self.bag), '--ros-args', '-r', f'__ns:={self.ns}',
                                 '-p', 'discovery_period_s:=0.1'])

    @property
    def what(self):
        return f'recorder trial {self.index} ({self.kind} {self.moment_s:.2f} s into the ' \
               'recording)'

    def step(self, now):
        """Advance the trial; return whether it is over (its process exited)."""
        if self.proc.poll():
            return True
        if self.recording_at is None and now >= self._looked + 0.05:
            self._looked = now
            if self._flushed_both():
                self.recording_at = now
                self.signals = _plan(self.kind, now + self.moment_s, self.gap_s)
        while self.signals and now >= self.signals[0][0]:
            self.proc.signal(self.signals.pop(0)[1])
        return False

    def _flushed_both(self):
        try:
            meta = rec.read_metadata_yaml(self.bag)
        except rec.BagError:
            return False                  # not created yet
        counts = {t['topic_metadata']['name']: t['message_count']
                  for t in meta['topics_with_message_count']}
        return bool(counts.get(f'{self.ns}/odom')) and bool(counts.get(f'{self.ns}/contact_path'))


def _stream(trials, seconds_cap):
    """Publish 200 Hz odometry to every live trial and carry out their stops."""
    start = time.monotonic()
    tick = start
    live = list(trials)
    while live and time.monotonic() < start + seconds_cap:
        now = time.monotonic()
        if now >= tick:
            for t in live:
                if t.proc.signalled_at is None or t.kind != 'SIGKILL':
                    t.odom.publish(_odom(t.sent))
                    t.sent += 1
            tick += 0.005
        live = [t for t in live if not t.step(now)]
        time.sleep(max(0.0, min(tick - time.monotonic(), 0.002)))
    return live


def _recover(trial, path_kind, ros_context, capfd, tmp_path):
    """Open a killed bag as a user would; return the recovery lines it printed."""
    capfd.readouterr()
    if path_kind == 'open_bag':
        opened = rec.open_bag(trial.bag)
        assert opened.recovered, f'{trial.what}: open_bag did not recover it: {opened.note}'
        return [line for line in opened.note.splitlines() if line]
    if path_kind == 'bag_report':
        from ros_sphere_robot.tools import bag_report
        rc = bag_report.main(['bag_report', str(trial.bag), '-o', str(tmp_path / 'report'),
                              '--no-plots', '--quiet', '--namespace', trial.ns])
        out = capfd.readouterr().out
        assert rc == 0, f'{trial.what}: bag_report failed:\n{out}'
        return [line for line in out.splitlines() if line.startswith('bag_report:')]
    from ros_sphere_robot.nodes.mcap_player_node import McapPlayerNode
    player = McapPlayerNode(str(trial.bag), context=ros_context, namespace=f'{trial.ns}_play')
    try:
        assert player.recovered, f'{trial.what}: mcap_player did not recover it'
    finally:
        player.destroy_node()
    err = capfd.readouterr().err
    return [line for line in err.splitlines() if 'unfinished' in line or 'recover' in line]


def _read_back(trial):
    """Read the bag with rosbags and with mcap; compare both with its metadata.yaml."""
    meta = rec.read_metadata_yaml(trial.bag)
    declared = {t['topic_metadata']['name']: t['message_count']
                for t in meta['topics_with_message_count']}
    with Reader(trial.bag) as reader:
        by_rosbags = Counter()
        stream = []
        for conn, _, data in reader.messages():
            msg = STORE.deserialize_cdr(bytes(data), conn.msgtype)   # every message decodes
            by_rosbags[conn.topic] += 1
            if conn.topic == f'{trial.ns}/odom':
                stream.append(msg.header.stamp.sec)
    with open(rec.resolve_bag_file(trial.bag), 'rb') as f:
        reader = make_reader(f)
        stats = reader.get_summary().statistics
        by_mcap = Counter(channel.topic for _, channel, _ in reader.iter_messages())
    total = sum(by_mcap.values())
    assert by_rosbags == by_mcap, f'{trial.what}: the two readers disagree'
    assert {t: n for t, n in declared.items() if n} == dict(by_mcap) \
        and meta['message_count'] == total == stats.message_count, (
        f'{trial.what}: metadata.yaml says {declared} ({meta["message_count"]}), the file '
        f'holds {dict(by_mcap)}')
    if total:
        assert meta['starting_time']['nanoseconds_since_epoch'] == stats.message_start_time
        assert meta['duration']['nanoseconds'] == \
            stats.message_end_time - stats.message_start_time
    first = stream[0] if stream else 0
    assert stream == list(range(first, first + len(stream))), (
        f'{trial.what}: the recorded stream has gaps')
    return by_mcap


def test_recorder_bags_are_complete_and_readable_after_any_stop(ros_context, tmp_path, capfd):
    from rclpy.node import Node
    rng = random.Random(SEED)
    kinds = [k for k in (*KINDS, 'SIGKILL') for _ in range(TRIALS // 4)]
    rng.shuffle(kinds)
    moments = [rng.uniform(0.2, 2.0) for _ in kinds]
    gaps = [rng.uniform(0.01, 0.5) for _ in kinds]      # of a repeated SIGINT
    recovery_paths = ('open_bag', 'bag_report', 'mcap_player')
    node = Node('shutdown_streamer', context=ros_context)
    trials = []
    try:
        for first in range(0, TRIALS, BATCH):
            batch = [_Trial(i, kinds[i], moments[i], gaps[i], node, tmp_path)
                     for i in range(first, min(first + BATCH, TRIALS))]
            trials += batch
            left = _stream(batch, 120.0)
            assert not left, 'no end: ' + ', '.join(
                f'{t.what}: recording {t.recording_at is not None}\n{t.proc.output()[-2000:]}'
                for t in left)
    finally:
        for t in trials:
            t.proc.kill()
        node.destroy_node()

    killed = 0
    for t in trials:
        if t.kind == 'SIGKILL':
            assert t.proc.popen.returncode == -signal.SIGKILL
            before = rec.read_bag_info(t.bag)
            assert not before.complete, f'{t.what}: a killed recorder cannot finish its bag'
            flushed = rec.read_metadata_yaml(t.bag)['message_count']
            path_kind = recovery_paths[killed % len(recovery_paths)]
            killed += 1
            lines = _recover(t, path_kind, ros_context, capfd, tmp_path / f'r{t.index}')
            assert len(lines) == 1 and 'recovered into a finished bag' in lines[0], (
                f'{t.what}: {path_kind} must say in one line that it recovered the bag: '
                f'{lines}')
            assert rec.read_bag_info(t.bag).complete
            counts = _read_back(t)
            assert sum(counts.values()) >= flushed, (
                f'{t.what}: its last flush reported {flushed} messages, recovered '
                f'{sum(counts.values())}')
        else:
            _assert_clean(t.proc, t.what)
            assert rec.read_bag_info(t.bag).complete, f'{t.what}: bag not finished'
            counts = _read_back(t)
            assert counts[f'{t.ns}/contact_path'] == 1, f'{t.what}: the latched message'
            assert counts[f'{t.ns}/odom'] >= 20, f'{t.what}: {counts}'
    with capfd.disabled():
        for t in trials:
            took = '' if t.kind == 'SIGKILL' else f'{t.proc.stop_s:.3f} s'
            print(f'recorder trial {t.index:2d} {t.kind:13s} at {t.moment_s:.2f} s: '
                  f'{took}', file=sys.stderr)
        clean = sorted(t.proc.stop_s for t in trials if t.kind != 'SIGKILL')
        print(f'recorder clean stops: max {clean[-1]:.3f} s, median '
              f'{clean[len(clean) // 2]:.3f} s', file=sys.stderr)
