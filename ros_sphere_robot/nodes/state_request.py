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
The robot's state on demand (:class:`StateRequest`), for nodes that need it only now and then.

path_input and trajectory_generator read the robot's state only to plan from it: instead of
200 Hz subscriptions to ``odom`` / ``joint_states`` that would cost them most of a core's
tenth for messages they never read, they subscribe while a request is open and retire the
subscriptions once one message of every topic is in.
"""

from __future__ import annotations

from functools import partial
from typing import Any, Callable, Mapping

from rclpy.node import Node

from ros_sphere_robot.adapters.qos import STATE_QOS

__all__ = ['StateRequest']

_NS = 1_000_000_000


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
