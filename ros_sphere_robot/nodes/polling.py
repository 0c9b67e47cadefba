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
Subscriptions that no executor dispatches: their owner takes the messages when it wants them.

Every message an executor dispatches costs its callback's whole round trip: the event, the
take, the call into Python. Measured here (docs/operation.md, "CPU budget"): a raw 200 Hz
subscription costs 4.2 % of a core on the events executor, and 2.3 % when its messages are
taken in batches from a 20 Hz timer instead. A node that needs every message but not at once
(the recorder), or only the newest one at the moment it computes (the controller's odometry,
the plant's command), takes them from a :class:`PolledReader`.

The reader's subscriptions belong to a second node of the same process and context that is
never added to an executor, so the middleware queues their messages (``keep_last`` of the
subscription's depth) until :meth:`PolledReader.take` takes them. The taking is the call that
rclpy's own executors and ``rclpy.wait_for_message`` make (``subscription.handle.take_message``);
it also returns the message's ``MessageInfo`` (source and reception timestamps), which the events
executor's callbacks do not get in rclpy 7.1.6. The second node is hidden (its name starts with
an underscore, so ``ros2 node list`` shows it only with ``--all``), offers no parameter services
and does not log to ``/rosout``; topic names are resolved by the owner (its namespace and
remappings), so ``--ros-args -r odom:=...`` applies to polled topics as to the others.
"""

from __future__ import annotations

from typing import Any, NamedTuple

from rclpy.node import Node
from rclpy.qos import QoSProfile

__all__ = ['Taken', 'PolledReader']


class Taken(NamedTuple):
    """One taken message: its CDR bytes and the middleware's timestamps [ns]."""

    data: bytes
    source_ns: int
    received_ns: int


class PolledReader:
    """
    Raw subscriptions whose messages are taken on demand, not dispatched by an executor.

    Parameters
    ----------
    owner : rclpy.node.Node
        The node the subscriptions are for; it resolves the topic names, and the reader's node
        is named after it (``_<owner>_polled``) in its namespace and context.

    Examples
    --------
    >>> reader = PolledReader(node)                       # doctest: +SKIP
    >>> odom = reader.subscribe(Odometry, 'odom', STATE_QOS)  # doctest: +SKIP
    >>> newest = reader.take_newest(odom)                 # doctest: +SKIP

    """

    def __init__(self, owner: Node) -> None:
        self._owner = owner
        self.node = Node(f'_{owner.get_name()}_polled', namespace=owner.get_namespace(),
                         context=owner.context, use_global_arguments=False,
                         enable_rosout=False, start_parameter_services=False)

    def subscribe(self, msg_type: type, topic: str, qos: QoSProfile) -> Any:
        """
        Subscribe to ``topic`` (resolved by the owner) for raw messages taken on demand.

        Returns
        -------
        rclpy.subscription.Subscription
            The handle to pass to :meth:`take` / :meth:`take_newest`.

        """
        name = self._owner.resolve_topic_name(topic)
        return self.node.create_subscription(msg_type, name, _never_called, qos, raw=True)

    @staticmethod
    def take(sub: Any) -> Taken | None:
        """Take the oldest queued message of ``sub``, or None when its queue is empty."""
        got = sub.handle.take_message(sub.msg_type, True)
        if got is None:
            return None
        data, info = got
        return Taken(data, int(info['source_timestamp']), int(info['received_timestamp']))

    @classmethod
    def take_newest(cls, sub: Any) -> Taken | None:
        """Take every queued message of ``sub``; return the newest (None when none was)."""
        newest = None
        while (got := cls.take(sub)) is not None:
            newest = got
        return newest

    def destroy(self) -> None:
        """Destroy the reader's node and its subscriptions."""
        self.node.destroy_node()


def _never_called(_data: bytes) -> None:  # pragma: no cover - no executor runs the reader
    """Stand-in callback: rclpy wants one, and no executor dispatches the reader's node."""
