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
``mcap_player``: replay a bag (directory or bare ``.mcap``) with its original timing.

The messages are published as the raw CDR bytes they were recorded as, each at its recorded
log time, scaled by ``--rate``, from ``--start-offset`` seconds into the bag, optionally in a
``--loop``, for a chosen set of topics (``--topics`` / ``--exclude``) under new names
(``--remap FROM TO``; ``FROM`` may be a namespace such as ``/robot1``). Each topic is offered
with the QoS it was recorded with (latched topics stay latched). With ``--clock [HZ]`` the
bag time is published on ``/clock`` (the bag's own ``/clock`` is then not replayed), so nodes
run with ``use_sim_time:=true`` follow the bag: a recorded goal path can drive a live stack,
and a recorded state stream can drive a controller.

The schedule is :func:`ros_sphere_robot.bag.playback_events`; this node only sleeps
and publishes. A bag whose recorder was killed is recovered into a finished bag first
(:func:`ros_sphere_robot.bag.open_bag`, logged in one line); one still being
recorded, a read-only one, or any with ``--no-recover`` is played as it is, up to its last
flushed chunk.

Topics: publishes the bag's topics (after remapping) and, with ``--clock``, ``/clock``.
Parameters: none besides ``use_sim_time``; everything is a command-line option.
"""

from __future__ import annotations

import argparse
import sys
import time
from typing import Any, Callable, Sequence

import rclpy
from rclpy.executors import ExternalShutdownException
from rclpy.node import Node
from rclpy.signals import SignalHandlerOptions
from rclpy.utilities import remove_ros_args

from ros_sphere_robot.adapters.qos import CLOCK_QOS
from ros_sphere_robot.adapters.recording import clock_bytes, message_class, offer_qos
from ros_sphere_robot.bag import (iter_messages, open_bag, playback_events, remap_topic,
                                  topic_selected)
from ros_sphere_robot.core.errors import SphereRobotError
from ros_sphere_robot.nodes.runtime import stop_on_signals

from rosgraph_msgs.msg import Clock

__all__ = ['McapPlayerNode', 'main']


class McapPlayerNode(Node):
    """
    Replay a rosbag2 MCAP bag with original timing, rate, offset, loop, filter and remap.

    Parameters
    ----------
    bag : str
        Bag directory or ``.mcap`` file.
    rate : float
        Speed factor (> 0).
    start_offset_s : float
        Seconds into the bag to start from.
    topics, exclude : sequence of str
        Patterns of recorded topic names to play / skip (absolute; fnmatch).
    remaps : mapping of str to str
        Topic (or namespace) renames.
    clock_hz : float
        Rate of ``/clock`` in bag time [Hz]; 0 for none.
    loop : bool
        Start again at the end.
    recover : bool
        Rewrite a bag whose recorder was killed into a finished one before playing it.

    """

    def __init__(self, bag: str, rate: float = 1.0, start_offset_s: float = 0.0,
                 topics: Sequence[str] = ('*',), exclude: Sequence[str] = (),
                 remaps: dict[str, str] | None = None, clock_hz: float = 0.0,
                 loop: bool = False, recover: bool = True, **kwargs: Any) -> None:
        super().__init__('mcap_player', **kwargs)
        self.bag = bag
        opened = open_bag(bag, recover=recover)
        if opened.note:
            self.get_logger().warning(opened.note)
        self.recovered = opened.recovered
        self.info = opened.info
        if not rate > 0.0:
            raise ValueError(f'--rate must be > 0, got {rate}')
        self.rate = rate
        self.loop = loop
        self.clock_period_ns = int(round(1e9 / clock_hz)) if clock_hz > 0.0 else 0
        self.start_ns = self.info.starting_time_ns + int(round(start_offset_s * 1e9))
        skip = list(exclude) + (['/clock'] if self.clock_period_ns else [])
        self.topics = [t.name for t in self.info.topics
                       if topic_selected(t.name, topics, skip, '/')]
        self._outputs: dict[str, Any] = {}
        for t in self.info.topics:
            if t.name not in self.topics:
                continue
            target = remap_topic(t.name, remaps or {})
            self._outputs[t.name] = self.create_publisher(
                message_class(t.type), target, offer_qos(t.offered_qos_profiles))
            self.get_logger().info(f'playing {t.name} -> {target} [{t.type}]')
        self._clock_pub = (self.create_publisher(Clock, '/clock', CLOCK_QOS)
                           if self.clock_period_ns else None)
        self.published = 0
        clock = ', publishing /clock' if self.clock_period_ns else ''
        self.get_logger().info(f'mcap_player ready: {len(self.topics)} topic(s) of {bag} at '
                               f'rate {rate:g}{clock}')

    def play(self, keep_going: Callable[[], bool], delay_s: float = 0.0) -> int:
        """
        Publish the bag (once, or until stopped when looping); return messages published.

        Parameters
        ----------
        keep_going : callable
            Polled between sleeps; playback stops when it returns False.
        delay_s : float
            Wall time to wait before the first message (lets subscribers match).

        Returns
        -------
        int
            Number of messages published (clock ticks excluded).

        """
        t0 = time.monotonic() + delay_s
        offset = 0.0
        span = max(self.info.end_time_ns - self.start_ns, 0) * 1e-9 / self.rate
        while True:
            messages = iter_messages(self.bag, self.topics, start_ns=self.start_ns)
            for event in playback_events(messages, self.start_ns, self.rate,
                                         self.clock_period_ns, offset):
                if not _sleep_until(t0 + event.due_s, keep_going):
                    return self.published
                if event.message is None:
                    if self._clock_pub is not None:
                        self._clock_pub.publish(clock_bytes(event.bag_time_ns))
                    continue
                self._outputs[event.message.topic].publish(event.message.data)
                self.published += 1
            if not self.loop or not keep_going():
                return self.published
            offset += span + 1e-3


def _sleep_until(deadline: float, keep_going: Callable[[], bool]) -> bool:
    while True:
        if not keep_going():
            return False
        remaining = deadline - time.monotonic()
        if remaining <= 0.0:
            return True
        time.sleep(min(remaining, 0.05))


def _remaps(pairs: Sequence[Sequence[str]]) -> dict[str, str]:
    out = {}
    for src, dst in pairs:
        if not src.startswith('/') or not dst.startswith('/'):
            raise SystemExit(f'mcap_player: --remap wants absolute names, got {src} {dst}')
        out[src] = dst
    return out


def _parser() -> argparse.ArgumentParser:
    parser = argparse.ArgumentParser(
        prog='mcap_player', description=__doc__.strip().split('\n\n')[1],
        epilog='Examples:\n'
               '  mcap_player bags/run1 --topics /robot1/goal_path --remap /robot1 /robot2\n'
               '  mcap_player run1_0.mcap --clock 100 --rate 2 --exclude "*/effort_cmd"\n',
        formatter_class=argparse.RawDescriptionHelpFormatter)
    parser.add_argument('bag', help='bag directory or .mcap file')
    parser.add_argument('-r', '--rate', type=float, default=1.0, help='speed factor (1.0)')
    parser.add_argument('-s', '--start-offset', type=float, default=0.0,
                        help='seconds into the bag to start at (0)')
    parser.add_argument('-l', '--loop', action='store_true', help='play in a loop')
    parser.add_argument('--topics', nargs='+', default=['*'],
                        help='recorded topic patterns to play (all)')
    parser.add_argument('--exclude', nargs='+', default=[], help='topic patterns to skip')
    parser.add_argument('--remap', nargs=2, action='append', default=[],
                        metavar=('FROM', 'TO'),
                        help='rename a topic, or every topic of a namespace '
                             '(--remap /robot1 /robot2); repeatable')
    parser.add_argument('--clock', type=float, nargs='?', const=100.0, default=0.0,
                        metavar='HZ', help='publish /clock in bag time (100 Hz if no value)')
    parser.add_argument('--recover', action=argparse.BooleanOptionalAction, default=True,
                        help='rewrite a bag whose recorder was killed into a finished one '
                             'before playing it (default); --no-recover plays it as it is')
    parser.add_argument('--delay', type=float, default=0.5,
                        help='seconds to wait before playing, for subscribers to match (0.5)')
    return parser


def main(argv: list[str] | None = None) -> int:
    """Play a bag, then exit (or loop until SIGINT/SIGTERM)."""
    argv = list(sys.argv if argv is None else argv)
    args = _parser().parse_args(remove_ros_args(argv)[1:])
    remaps = _remaps(args.remap)
    # SIGINT / SIGTERM end the playback between two messages, as in the other executables.
    rclpy.init(args=argv, signal_handler_options=SignalHandlerOptions.NO)
    stop = stop_on_signals()
    node = None
    try:
        node = McapPlayerNode(args.bag, rate=args.rate, start_offset_s=args.start_offset,
                              topics=args.topics, exclude=args.exclude, remaps=remaps,
                              clock_hz=args.clock, loop=args.loop, recover=args.recover)
        context = node.context
        node.play(lambda: context.ok() and not stop.done(), delay_s=args.delay)
    except (KeyboardInterrupt, ExternalShutdownException):
        pass
    except (SphereRobotError, ValueError) as exc:
        print(f'mcap_player: {exc}', file=sys.stderr)
        return 1
    finally:
        if node is not None:
            print(f'mcap_player: published {node.published} messages', file=sys.stderr)
            node.destroy_node()
        rclpy.try_shutdown()
    return 0


if __name__ == '__main__':
    raise SystemExit(main())
