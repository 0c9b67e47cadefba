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
QoS profiles as rosbag2 stores them, and their ``offered_qos_profiles`` YAML.

:class:`QosProfile` holds one profile with rmw's policy names and durations in nanoseconds
(:data:`INFINITE_NS`: infinite); :func:`qos_yaml` and :func:`parse_qos_yaml` write and read the
form of the channel metadata and metadata.yaml (rosbag2 version 9 names; the integers of
version <= 8 and the Foxy-era infinities are read too). The conversions from and to rclpy's
``QoSProfile`` are in :mod:`ros_sphere_robot.adapters.recording`.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Any, Mapping, Sequence

from ros_sphere_robot.bag.yamltext import dump
from ros_sphere_robot.core.errors import InvalidInputError
import yaml

__all__ = ['INFINITE_NS', 'QosProfile', 'qos_yaml', 'parse_qos_yaml']

INFINITE_NS = 9223372036854775807
"""rmw's infinite duration, {sec: 9223372036, nsec: 854775807}, in nanoseconds."""


_HISTORY = ('system_default', 'keep_last', 'keep_all', 'unknown')
_RELIABILITY = ('system_default', 'reliable', 'best_effort', 'unknown', 'best_available')
_DURABILITY = ('system_default', 'transient_local', 'volatile', 'unknown', 'best_available')
_LIVELINESS = ('system_default', 'automatic', 'manual_by_node', 'manual_by_topic', 'unknown',
               'best_available')


def _policy(value: Any, names: tuple[str, ...], what: str) -> str:
    if isinstance(value, bool):
        raise InvalidInputError(f'QoS {what} must be a name or an rmw enum value, got {value!r}')
    if isinstance(value, int):
        if 0 <= value < len(names):
            return names[value]
        raise InvalidInputError(f'QoS {what} enum value {value} is unknown')
    text = str(value).lower()
    if text not in names:
        raise InvalidInputError(f'QoS {what} {value!r} is not one of {", ".join(names)}')
    return text


def _time_to_ns(node: Any) -> int:
    if isinstance(node, Mapping):
        ns = int(node.get('sec', 0)) * 1_000_000_000 + int(node.get('nsec', 0))
    else:
        ns = int(node)
    # Foxy-era "infinite" encodings (Fast DDS, Cyclone) mean the same as INFINITE_NS.
    if ns >= INFINITE_NS or ns == 0x7FFFFFFF * 1_000_000_000 + 0xFFFFFFFF:
        return INFINITE_NS
    return ns


def _ns_to_time(ns: int) -> dict[str, int]:
    return {'sec': ns // 1_000_000_000, 'nsec': ns % 1_000_000_000}


@dataclass(frozen=True)
class QosProfile:
    """
    A QoS profile as rosbag2 stores it (policy names as rmw's strings, durations in ns).

    Attributes
    ----------
    history : str
        ``keep_last``, ``keep_all``, ``system_default`` or ``unknown`` (discovery reports
        ``unknown`` for remote publishers).
    depth : int
        History depth [messages] (0 when unknown).
    reliability : str
        ``reliable``, ``best_effort``, ...
    durability : str
        ``volatile`` or ``transient_local`` (latched), ...
    deadline_ns, lifespan_ns, liveliness_lease_duration_ns : int
        Durations [ns]; :data:`INFINITE_NS` or 0 (unspecified) for "none".
    liveliness : str
        ``automatic``, ``manual_by_topic``, ...
    avoid_ros_namespace_conventions : bool
        As in rmw.

    """

    history: str = 'keep_last'
    depth: int = 10
    reliability: str = 'reliable'
    durability: str = 'volatile'
    deadline_ns: int = INFINITE_NS
    lifespan_ns: int = INFINITE_NS
    liveliness: str = 'automatic'
    liveliness_lease_duration_ns: int = INFINITE_NS
    avoid_ros_namespace_conventions: bool = False

    def __post_init__(self) -> None:
        object.__setattr__(self, 'history', _policy(self.history, _HISTORY, 'history'))
        object.__setattr__(self, 'reliability',
                           _policy(self.reliability, _RELIABILITY, 'reliability'))
        object.__setattr__(self, 'durability',
                           _policy(self.durability, _DURABILITY, 'durability'))
        object.__setattr__(self, 'liveliness',
                           _policy(self.liveliness, _LIVELINESS, 'liveliness'))
        if isinstance(self.depth, bool) or not isinstance(self.depth, int) or self.depth < 0:
            raise InvalidInputError(f'QoS depth must be an integer >= 0, got {self.depth!r}')

    @property
    def latched(self) -> bool:
        """Whether late subscribers get the last messages (``transient_local``)."""
        return self.durability == 'transient_local'

    def to_dict(self) -> dict[str, Any]:
        """Return the rosbag2 (version 9) YAML mapping of this profile."""
        return {
            'history': self.history, 'depth': self.depth, 'reliability': self.reliability,
            'durability': self.durability, 'deadline': _ns_to_time(self.deadline_ns),
            'lifespan': _ns_to_time(self.lifespan_ns), 'liveliness': self.liveliness,
            'liveliness_lease_duration': _ns_to_time(self.liveliness_lease_duration_ns),
            'avoid_ros_namespace_conventions': self.avoid_ros_namespace_conventions,
        }

    @classmethod
    def from_dict(cls, data: Mapping[str, Any]) -> QosProfile:
        """Build a profile from a rosbag2 YAML mapping (version <= 8 integers or 9 names)."""
        return cls(history=data.get('history', 'keep_last'), depth=int(data.get('depth', 0)),
                   reliability=data.get('reliability', 'reliable'),
                   durability=data.get('durability', 'volatile'),
                   deadline_ns=_time_to_ns(data.get('deadline', 0)),
                   lifespan_ns=_time_to_ns(data.get('lifespan', 0)),
                   liveliness=data.get('liveliness', 'automatic'),
                   liveliness_lease_duration_ns=_time_to_ns(
                       data.get('liveliness_lease_duration', 0)),
                   avoid_ros_namespace_conventions=bool(
                       data.get('avoid_ros_namespace_conventions', False)))


def qos_yaml(profiles: Sequence[QosProfile]) -> str:
    """Return the ``offered_qos_profiles`` YAML text of an MCAP channel (rosbag2 form)."""
    if not profiles:
        return ''
    return dump([p.to_dict() for p in profiles])


def parse_qos_yaml(text: str | Sequence[Mapping[str, Any]] | None) -> tuple[QosProfile, ...]:
    """
    Parse ``offered_qos_profiles`` from channel metadata (a YAML string) or metadata.yaml.

    Parameters
    ----------
    text : str or sequence of mapping or None
        The YAML text, or the already-parsed sequence (metadata.yaml version 9).

    Returns
    -------
    tuple of QosProfile
        Empty for empty input.

    """
    if not text:
        return ()
    items = yaml.safe_load(text) if isinstance(text, str) else text
    if not items:
        return ()
    return tuple(QosProfile.from_dict(item) for item in items)
