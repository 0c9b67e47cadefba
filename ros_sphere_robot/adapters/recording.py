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
Recording and playback conversions between rclpy and :mod:`ros_sphere_robot.bag`.

* QoS: rclpy ``QoSProfile`` <-> bag :class:`~ros_sphere_robot.bag.QosProfile`;
  the subscription QoS a recorder requests for a set of offered profiles, and the QoS a player
  offers for recorded ones (the rules of rosbag2's ``Rosbag2QoS``: reliable / transient_local
  only when every publisher offers it).
* Message classes from type strings, and serialized ``/clock`` messages.
"""

from __future__ import annotations

import importlib
from typing import Any, Sequence

from rclpy.duration import Duration
from rclpy.qos import (DurabilityPolicy, HistoryPolicy, LivelinessPolicy, QoSProfile,
                       ReliabilityPolicy)
from rclpy.serialization import serialize_message

from ros_sphere_robot.bag import INFINITE_NS, QosProfile
from ros_sphere_robot.core.errors import InvalidInputError

from rosgraph_msgs.msg import Clock

__all__ = ['qos_from_rclpy', 'qos_to_rclpy', 'request_qos', 'offer_qos', 'message_class',
           'clock_bytes']

_HISTORY = {'keep_last': HistoryPolicy.KEEP_LAST, 'keep_all': HistoryPolicy.KEEP_ALL,
            'system_default': HistoryPolicy.SYSTEM_DEFAULT}
_RELIABILITY = {'reliable': ReliabilityPolicy.RELIABLE,
                'best_effort': ReliabilityPolicy.BEST_EFFORT,
                'system_default': ReliabilityPolicy.SYSTEM_DEFAULT}
_DURABILITY = {'volatile': DurabilityPolicy.VOLATILE,
               'transient_local': DurabilityPolicy.TRANSIENT_LOCAL,
               'system_default': DurabilityPolicy.SYSTEM_DEFAULT}
_LIVELINESS = {'automatic': LivelinessPolicy.AUTOMATIC,
               'manual_by_topic': LivelinessPolicy.MANUAL_BY_TOPIC,
               'system_default': LivelinessPolicy.SYSTEM_DEFAULT}


def _ns(duration: Any) -> int:
    return int(getattr(duration, 'nanoseconds', duration))


def qos_from_rclpy(profile: QoSProfile) -> QosProfile:
    """Convert an rclpy profile (e.g. a discovered publisher's) to the core's."""
    return QosProfile(history=int(profile.history), depth=int(profile.depth),
                      reliability=int(profile.reliability), durability=int(profile.durability),
                      deadline_ns=_ns(profile.deadline), lifespan_ns=_ns(profile.lifespan),
                      liveliness=int(profile.liveliness),
                      liveliness_lease_duration_ns=_ns(profile.liveliness_lease_duration),
                      avoid_ros_namespace_conventions=bool(
                          profile.avoid_ros_namespace_conventions))


def qos_to_rclpy(profile: QosProfile, depth: int | None = None) -> QoSProfile:
    """
    Convert a core profile to an rclpy one; unknown policies become the defaults.

    Parameters
    ----------
    profile : QosProfile
        The recorded profile.
    depth : int, optional
        Override the history depth (keep_last).

    Returns
    -------
    rclpy.qos.QoSProfile

    """
    history = _HISTORY.get(profile.history, HistoryPolicy.KEEP_LAST)
    qos = QoSProfile(history=history,
                     depth=depth if depth is not None else max(profile.depth, 1),
                     reliability=_RELIABILITY.get(profile.reliability,
                                                  ReliabilityPolicy.RELIABLE),
                     durability=_DURABILITY.get(profile.durability, DurabilityPolicy.VOLATILE),
                     liveliness=_LIVELINESS.get(profile.liveliness, LivelinessPolicy.AUTOMATIC))
    for name, ns in (('deadline', profile.deadline_ns), ('lifespan', profile.lifespan_ns),
                     ('liveliness_lease_duration', profile.liveliness_lease_duration_ns)):
        if 0 < ns < INFINITE_NS:
            setattr(qos, name, Duration(nanoseconds=ns))
    return qos


def request_qos(offers: Sequence[QosProfile], depth: int = 100) -> QoSProfile:
    """
    Return the subscription QoS that connects to every offered publisher profile.

    Reliable only if every publisher is reliable; transient_local (to receive latched
    messages) only if every publisher is transient_local, as rosbag2's recorder does.

    Parameters
    ----------
    offers : sequence of QosProfile
        The publishers' offered profiles.
    depth : int
        keep_last depth of the subscription (large enough for 200 Hz bursts).

    Returns
    -------
    rclpy.qos.QoSProfile

    """
    reliable = bool(offers) and all(o.reliability == 'reliable' for o in offers)
    latched = bool(offers) and all(o.durability == 'transient_local' for o in offers)
    return QoSProfile(history=HistoryPolicy.KEEP_LAST, depth=depth,
                      reliability=(ReliabilityPolicy.RELIABLE if reliable
                                   else ReliabilityPolicy.BEST_EFFORT),
                      durability=(DurabilityPolicy.TRANSIENT_LOCAL if latched
                                  else DurabilityPolicy.VOLATILE))


def offer_qos(recorded: Sequence[QosProfile], depth: int = 100) -> QoSProfile:
    """
    Return the publisher QoS a player offers for a topic recorded with these profiles.

    The first recorded profile's reliability and durability, if all recorded publishers
    agree; otherwise reliable + volatile. Latched topics keep the recorded depth (at least 1),
    streams use ``depth``.

    Parameters
    ----------
    recorded : sequence of QosProfile
        The topic's ``offered_qos_profiles``.
    depth : int
        keep_last depth for non-latched topics.

    Returns
    -------
    rclpy.qos.QoSProfile

    """
    if not recorded:
        return QoSProfile(depth=depth)
    first = recorded[0]
    same = all((p.reliability, p.durability) == (first.reliability, first.durability)
               for p in recorded)
    if not same:
        return QoSProfile(depth=depth)
    if first.latched:
        return QoSProfile(history=HistoryPolicy.KEEP_LAST, depth=max(first.depth, 1),
                          reliability=_RELIABILITY.get(first.reliability,
                                                       ReliabilityPolicy.RELIABLE),
                          durability=DurabilityPolicy.TRANSIENT_LOCAL)
    return QoSProfile(history=HistoryPolicy.KEEP_LAST, depth=depth,
                      reliability=_RELIABILITY.get(first.reliability,
                                                   ReliabilityPolicy.RELIABLE),
                      durability=DurabilityPolicy.VOLATILE)


def message_class(type_name: str) -> type:
    """Import the message class of ``pkg/msg/Type`` (or ``pkg/Type``)."""
    parts = type_name.split('/')
    if len(parts) == 2:
        parts = [parts[0], 'msg', parts[1]]
    if len(parts) != 3:
        raise InvalidInputError(f'message type {type_name!r} is not of the form pkg/msg/Type')
    module = importlib.import_module(f'{parts[0]}.{parts[1]}')
    return getattr(module, parts[2])


def clock_bytes(time_ns: int) -> bytes:
    """Return a serialized ``rosgraph_msgs/msg/Clock`` holding ``time_ns``."""
    msg = Clock()
    msg.clock.sec, msg.clock.nanosec = divmod(int(time_ns), 1_000_000_000)
    return serialize_message(msg)
