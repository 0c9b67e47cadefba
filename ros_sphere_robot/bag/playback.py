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
The playback schedule: when a player publishes each message and each ``/clock`` tick.

:func:`playback_events` maps the log times of a bag's messages to wall seconds after playback
started (scaled by the rate, offset to chain loops) and interleaves ``/clock`` ticks; a player
only sleeps until each :class:`PlaybackEvent` is due and publishes it.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Iterable, Iterator

from ros_sphere_robot.bag.reader import RawMessage
from ros_sphere_robot.core.errors import InvalidInputError

__all__ = ['PlaybackEvent', 'playback_events']


@dataclass(frozen=True)
class PlaybackEvent:
    """
    One thing a player does at one time.

    Attributes
    ----------
    due_s : float
        When, in wall seconds after playback started.
    bag_time_ns : int
        The bag time it corresponds to [ns] (the ``/clock`` value of a clock tick).
    message : RawMessage or None
        The message to publish, or None for a ``/clock`` tick.

    """

    due_s: float
    bag_time_ns: int
    message: RawMessage | None


def playback_events(messages: Iterable[RawMessage], start_ns: int, rate: float = 1.0,
                    clock_period_ns: int = 0, time_offset_s: float = 0.0
                    ) -> Iterator[PlaybackEvent]:
    """
    Schedule messages (and ``/clock`` ticks) for playback with the original timing.

    Parameters
    ----------
    messages : iterable of RawMessage
        In log-time order, all at or after ``start_ns``.
    start_ns : int
        Bag time that maps to wall time ``time_offset_s`` [ns].
    rate : float
        Playback speed factor (2.0: twice as fast).
    clock_period_ns : int
        Period of ``/clock`` ticks in bag time [ns]; 0 for none. Ticks start at ``start_ns``
        and precede messages of the same time.
    time_offset_s : float
        Wall time of ``start_ns`` (used to chain loops).

    Yields
    ------
    PlaybackEvent
        In non-decreasing ``due_s``.

    """
    if not rate > 0.0:
        raise InvalidInputError(f'playback rate must be > 0, got {rate!r}')
    next_tick = start_ns

    def due(t_ns: int) -> float:
        return time_offset_s + (t_ns - start_ns) * 1e-9 / rate

    for msg in messages:
        if clock_period_ns > 0:
            while next_tick <= msg.log_time_ns:
                yield PlaybackEvent(due(next_tick), next_tick, None)
                next_tick += clock_period_ns
        yield PlaybackEvent(due(msg.log_time_ns), msg.log_time_ns, msg)
