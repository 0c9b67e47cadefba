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
``mcap_recorder``: record the robot's topics as raw CDR into a rosbag2-compatible MCAP bag.

Every ``discovery_period_s`` the node looks at the ROS graph; each topic that matches
``topics`` (and not ``exclude``) and has a publisher gets a raw subscription whose QoS is
adapted to the publishers' offers (reliable / transient_local when all of them offer it, so
latched plans are received even when published before the recorder started). Topics that
appear later are picked up the same way. Messages are written by
:class:`ros_sphere_robot.bag.BagWriter`, as rosbag2 writes them:

* on wall-clock time the subscriptions are polled (:class:`ros_sphere_robot.nodes.polling.
  PolledReader`): every ``take_period_s`` the queued messages of all topics are taken, in the
  order they were received, with ``log_time`` = the middleware's reception time and
  ``publish_time`` = the publisher's source time [ns]. Taking in batches costs about half of what
  an executor callback per message does (docs/operation.md, "CPU budget"); ``queue_depth`` must
  hold what a topic publishes in one period (the default holds 5 s at 200 Hz);
* with ``use_sim_time`` each message is written in its callback with ``log_time`` =
  ``publish_time`` = the node's (simulated) clock at receipt: the middleware's timestamps are
  wall-clock time.

A new bag directory ``output_dir/<bag_prefix>_YYYY_MM_DD-HH_MM_SS`` per run (never an existing
one; with ``bag_subdir``, the bag is that directory inside it, as ``run_stack`` lays out a run:
``bags/robot1_2026_12_17-11_14_19/bag``), or exactly ``bag_name`` if given (refused if it
exists). SIGINT / SIGTERM finish the bag
(summary, statistics, metadata.yaml); a SIGKILL loses at most the last ``flush_interval_s``.
At start, the unfinished bags an earlier, killed recorder left under ``output_dir`` with the
same ``bag_prefix`` (and that no live recorder holds) are recovered, one WARN line each
(``bag.recover_abandoned_bags``).

Topics
------
Subscribes to the selected topics of the graph (default: every topic under the node's namespace
and ``/clock``); publishes nothing.

Parameters (:class:`~ros_sphere_robot.params.mcap_recorder.RecorderParams`, all read-only)
------------------------------------------------------------------------------------------
``topics``, ``exclude``, ``output_dir``, ``bag_name``, ``bag_prefix``, ``bag_subdir``,
``chunk_size``, ``flush_interval_s``, ``compression``, ``fsync``, ``discovery_period_s``,
``queue_depth``, ``take_period_s``.
Command-line options (``mcap_recorder --help``) set the same parameters.
"""

from __future__ import annotations

import argparse
from pathlib import Path
import sys
import time
from typing import Any, Callable, Sequence

import rclpy
from rclpy.exceptions import InvalidHandle
from rclpy.executors import ExternalShutdownException
from rclpy.node import Node
from rclpy.parameter import Parameter
from rclpy.signals import SignalHandlerOptions
from rclpy.utilities import remove_ros_args

from ros_sphere_robot.adapters.recording import message_class, qos_from_rclpy, request_qos
from ros_sphere_robot.bag import (BagWriter, BagWriterOptions, new_bag_dir,
                                  recover_abandoned_bags, topic_selected)
from ros_sphere_robot.core.errors import SphereRobotError
from ros_sphere_robot.nodes.parameters import DataclassParameters
from ros_sphere_robot.nodes.polling import PolledReader
from ros_sphere_robot.nodes.runtime import spin, stop_on_signals
from ros_sphere_robot.params.mcap_recorder import RecorderParams

__all__ = ['McapRecorderNode', 'main']


class McapRecorderNode(Node):
    """Record the robot's topics into a rosbag2-compatible MCAP bag (one new bag per run)."""

    def __init__(self, parameter_overrides: Sequence[Parameter] = (), **kwargs: Any) -> None:
        super().__init__('mcap_recorder', parameter_overrides=list(parameter_overrides),
                         **kwargs)
        self.params = DataclassParameters(self, RecorderParams).value
        p = self.params
        options = BagWriterOptions(chunk_size=p.chunk_size, flush_interval_s=p.flush_interval_s,
                                   compression=p.compression, fsync=p.fsync)
        if not p.bag_name:
            # A bag its recorder could not finish (SIGKILL, power loss) is made readable the
            # next time a recorder starts in the same place (one line each).
            for note in recover_abandoned_bags(p.output_dir, p.bag_prefix, options,
                                               p.bag_subdir):
                self.get_logger().warning(note)
        if p.bag_name:
            bag_dir = Path(p.bag_name)
        else:
            bag_dir = new_bag_dir(p.output_dir, p.bag_prefix)
            bag_dir = bag_dir / p.bag_subdir if p.bag_subdir else bag_dir
        self.writer = BagWriter(bag_dir, options, custom_data={
            'recorder': self.get_fully_qualified_name()})
        self._sim_time = bool(self.get_parameter('use_sim_time').value)
        self._reader = None if self._sim_time else PolledReader(self)
        self._recorded: dict[str, Any] = {}
        self._polled: list[tuple[int, Any]] = []
        self._failed: set[str] = set()
        self.get_logger().info(f'mcap_recorder ready: recording to {self.writer.path}')
        self._discover_timer = self.create_timer(p.discovery_period_s, self._on_discover)
        self._flush_timer = self.create_timer(min(0.1, p.flush_interval_s / 5.0),
                                              self._on_flush)
        if self._reader is not None:
            self._take_timer = self.create_timer(p.take_period_s, self._on_take)
        self._on_discover()

    @property
    def recorded_topics(self) -> list[str]:
        """Topics subscribed so far."""
        return sorted(self._recorded)

    def _callback(self, channel_id: int) -> Callable[[bytes], None]:
        write = self.writer.write
        clock = self.get_clock()

        def on_sim_message(data: bytes) -> None:
            write(channel_id, data, clock.now().nanoseconds)
        return on_sim_message

    def _subscribe(self, msg_type: type, name: str, channel_id: int, qos: Any) -> Any:
        if self._reader is None:
            return self.create_subscription(msg_type, name, self._callback(channel_id), qos,
                                            raw=True)
        sub = self._reader.subscribe(msg_type, name, qos)
        self._polled.append((channel_id, sub))
        return sub

    def _on_take(self) -> None:
        """Write every queued message of every polled topic, in the order of reception."""
        take = PolledReader.take
        batch = []
        for cid, sub in self._polled:
            while (got := take(sub)) is not None:
                batch.append((got.received_ns, got.source_ns, cid, got.data))
        batch.sort(key=_received)
        write = self.writer.write
        for received_ns, source_ns, cid, data in batch:
            write(cid, data, received_ns, source_ns)

    def take_pending(self) -> None:
        """
        Write what the polled subscriptions still hold (before the bag is finished).

        Their queues outlive a shut-down context (after SIGINT), so the last period is kept.
        """
        if self._reader is None:
            return
        try:
            self._on_take()
        except (RuntimeError, InvalidHandle) as exc:
            print(f'mcap_recorder: the last queued messages were lost: {exc}', file=sys.stderr)

    def _on_discover(self) -> None:
        if not self.context.ok():
            return                          # shutting down: the graph is gone
        p = self.params
        ns = self.get_namespace()
        for name, types in self.get_topic_names_and_types():
            if name in self._recorded or name in self._failed:
                continue
            if not topic_selected(name, p.topic_patterns, p.exclude_patterns, ns):
                continue
            infos = self.get_publishers_info_by_topic(name)
            if not infos:
                continue
            type_name = types[0]
            offers = [qos_from_rclpy(i.qos_profile) for i in infos]
            digest = next((str(i.topic_type_hash) for i in infos
                           if _valid_hash(str(i.topic_type_hash))), None)
            try:
                cid = self.writer.add_topic(name, type_name, offers, digest)
                msg_type = message_class(type_name)
            except (SphereRobotError, ImportError, AttributeError, ValueError) as exc:
                self._failed.add(name)
                self.get_logger().error(f'not recording {name} ({type_name}): {exc}')
                continue
            self._recorded[name] = self._subscribe(msg_type, name, cid,
                                                   request_qos(offers, p.queue_depth))
            self.get_logger().info(f'recording {name} [{type_name}]')

    def _on_flush(self) -> None:
        self.writer.flush_if_due(time.monotonic_ns())

    def destroy_reader(self) -> None:
        """Destroy the polled subscriptions' node (call before ``destroy_node``)."""
        if self._reader is not None:
            self._reader.destroy()
            self._reader = None
            self._polled = []

    def finish(self) -> None:
        """Finish the bag (summary, statistics, metadata.yaml); idempotent."""
        if self.writer.closed:
            return
        self.take_pending()
        info = self.writer.close()
        counts = ', '.join(f'{t.name}: {t.message_count}' for t in info.topics)
        text = f'bag {info.path} closed: {info.message_count} messages ({counts})'
        if self.context.ok():
            self.get_logger().info(text)
        else:  # after SIGINT/SIGTERM the context (and /rosout) is already shut down
            print(f'mcap_recorder: {text}', file=sys.stderr)


def _received(item: tuple[int, int, int, bytes]) -> int:
    return item[0]


def _valid_hash(digest: str) -> bool:
    # Discovery reports an all-zero hash for publishers that do not send one.
    return digest.startswith('RIHS01_') and set(digest[7:]) != {'0'}


def _parser() -> argparse.ArgumentParser:
    parser = argparse.ArgumentParser(
        prog='mcap_recorder', description=McapRecorderNode.__doc__,
        epilog='Examples:\n'
               '  ros2 run ros_sphere_robot mcap_recorder --ros-args -r __ns:=/robot1\n'
               '  mcap_recorder -d bags --topics odom joint_states --ros-args -r '
               '__ns:=/robot1\n'
               'ROS parameters (--ros-args -p name:=value) are the same as the options.',
        formatter_class=argparse.RawDescriptionHelpFormatter)
    parser.add_argument('topics', nargs='*',
                        help='topic patterns (default: every topic under the namespace, and '
                             '/clock)')
    parser.add_argument('-o', '--output', dest='bag_name', help='exact bag directory to create')
    parser.add_argument('-d', '--output-dir', dest='output_dir',
                        help='directory for a new time-stamped bag (default .)')
    parser.add_argument('--prefix', dest='bag_prefix', help='bag name prefix (rosbag2)')
    parser.add_argument('--subdir', dest='bag_subdir',
                        help="the bag's directory inside the new time-stamped one (e.g. bag)")
    parser.add_argument('--exclude', nargs='+', help='topic patterns not to record')
    parser.add_argument('--chunk-size', dest='chunk_size', type=int, help='bytes per chunk')
    parser.add_argument('--flush-interval', dest='flush_interval_s', type=float,
                        help='seconds between flushes (what a crash may lose)')
    parser.add_argument('--compression', choices=('none', 'zstd', 'lz4'))
    return parser


def _overrides(args: argparse.Namespace) -> list[Parameter]:
    out = []
    for name in ('bag_name', 'output_dir', 'bag_prefix', 'bag_subdir', 'chunk_size',
                 'flush_interval_s', 'compression'):
        value = getattr(args, name)
        if value is not None:
            out.append(Parameter(name, value=value))
    if args.topics:
        out.append(Parameter('topics', value=', '.join(args.topics)))
    if args.exclude:
        out.append(Parameter('exclude', value=', '.join(args.exclude)))
    return out


def main(argv: list[str] | None = None) -> int:
    """Run the recorder until SIGINT/SIGTERM, then finish the bag."""
    argv = list(sys.argv if argv is None else argv)
    args = _parser().parse_args(remove_ros_args(argv)[1:])
    rclpy.init(args=argv, signal_handler_options=SignalHandlerOptions.NO)
    stop = stop_on_signals()
    node = None
    try:
        node = McapRecorderNode(_overrides(args))
        spin(node, until=stop)
    except (KeyboardInterrupt, ExternalShutdownException):
        pass
    except SphereRobotError as exc:
        print(f'mcap_recorder: {exc}', file=sys.stderr)
        return 1
    except Exception:  # noqa: B902 - any error, but only the shutdown race is benign
        if node is None or node.context.ok():
            raise
        # SIGINT / SIGTERM shut the context down while a timer callback was running (graph
        # discovery, a take): the recorder is stopping, not failing; the bag is finished below.
    finally:
        if node is not None:
            node.finish()
            node.destroy_reader()
            node.destroy_node()
        rclpy.try_shutdown()
    return 0


if __name__ == '__main__':
    raise SystemExit(main())
