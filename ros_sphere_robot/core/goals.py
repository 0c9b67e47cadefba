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
Goal lifecycle bookkeeping: ids, acceptance stamps, the status of each goal (pure).

A goal (a ``goal_path`` or ``goal_pose``) gets a 16-byte id (a UUID, as ``action_msgs/GoalInfo``)
and its acceptance stamp [ns], which is also the header stamp of its ``contact_path``: the stamp
is how the trajectory generator finds a contact path's goal in ``goal_status``. Its life::

    accepted -> executing -> succeeded
        |           |------> aborted   (refused by the planner, a state discontinuity)
        |           '------> canceled  (superseded by a newer goal, the stop service)
        '------> aborted / canceled
    rejected (never accepted: a bad input; reported as ABORTED)

Terminal states are final: a late or repeated event never revives a goal, which is what lets
every node ignore the latched work of a goal that has ended. Status codes are those of
``action_msgs/GoalStatus``; a rejected goal, which an action server would never list, is listed
as ABORTED, its event (``goal_events``) saying ``rejected``.

One goal, several deliveries: a sender that cannot know when path_input has matched it (a
short-lived ``ros2 topic pub``) repeats its goal; :class:`DuplicateDeliveries` tells the first
delivery of a goal message from its repeats.
"""

from __future__ import annotations

from dataclasses import dataclass, replace
import enum
from typing import Hashable
import uuid

from ros_sphere_robot.core.errors import InvalidInputError

__all__ = ['GoalEvent', 'GoalRecord', 'GoalBook', 'EVENT_STATUS', 'TERMINAL_STATUSES',
           'STATUS_NAMES', 'DuplicateDeliveries', 'new_goal_id', 'format_goal_id', 'format_event',
           'parse_event']


class GoalEvent(str, enum.Enum):
    """A transition of a goal, as its word on ``goal_events``."""

    ACCEPTED = 'accepted'
    REJECTED = 'rejected'
    EXECUTING = 'executing'
    SUCCEEDED = 'succeeded'
    ABORTED = 'aborted'
    CANCELED = 'canceled'
    SUPERSEDED = 'superseded'


# action_msgs/GoalStatus codes
_ACCEPTED, _EXECUTING, _SUCCEEDED, _CANCELED, _ABORTED = 1, 2, 4, 5, 6

#: Status code (``action_msgs/GoalStatus.status``) each event leads to.
EVENT_STATUS = {GoalEvent.ACCEPTED: _ACCEPTED, GoalEvent.EXECUTING: _EXECUTING,
                GoalEvent.SUCCEEDED: _SUCCEEDED, GoalEvent.CANCELED: _CANCELED,
                GoalEvent.SUPERSEDED: _CANCELED, GoalEvent.ABORTED: _ABORTED,
                GoalEvent.REJECTED: _ABORTED}
#: Codes after which a goal never changes again.
TERMINAL_STATUSES = frozenset({_SUCCEEDED, _CANCELED, _ABORTED})
#: Readable names of the codes.
STATUS_NAMES = {0: 'unknown', _ACCEPTED: 'accepted', _EXECUTING: 'executing', 3: 'canceling',
                _SUCCEEDED: 'succeeded', _CANCELED: 'canceled', _ABORTED: 'aborted'}


def new_goal_id() -> bytes:
    """Return a new random goal id (16 bytes, UUID version 4)."""
    return uuid.uuid4().bytes


def format_goal_id(goal_id: bytes) -> str:
    """Return the canonical text of a 16-byte goal id (``8-4-4-4-12`` hex digits)."""
    return str(uuid.UUID(bytes=bytes(goal_id)))


def format_event(goal_id: bytes, event: GoalEvent, reason: str = '') -> str:
    """Return the ``goal_events`` line ``'<uuid> <event>[: <reason>]'``."""
    text = f'{format_goal_id(goal_id)} {GoalEvent(event).value}'
    return f'{text}: {reason}' if reason else text


def parse_event(text: str) -> tuple[bytes, GoalEvent, str]:
    """
    Parse a ``goal_events`` line into (goal id, event, reason).

    Raises
    ------
    InvalidInputError
        Not of the form ``'<uuid> <event>[: <reason>]'`` with a known event.

    """
    head, _, reason = str(text).partition(': ')
    parts = head.split(' ')
    try:
        if len(parts) != 2:
            raise ValueError('expected "<uuid> <event>"')
        return uuid.UUID(parts[0]).bytes, GoalEvent(parts[1]), reason
    except ValueError as exc:
        raise InvalidInputError(f'goal event {text!r} is not "<uuid> <event>[: <reason>]" '
                                f'({exc})') from None


@dataclass(frozen=True)
class GoalRecord:
    """
    One goal: its id, acceptance stamp and current status.

    Attributes
    ----------
    goal_id : bytes
        16-byte UUID.
    stamp_ns : int
        Acceptance (or rejection) stamp on the node clock [ns]; the header stamp of the
        goal's ``contact_path``.
    status : int
        ``action_msgs/GoalStatus`` code.
    reason : str
        Why it has this status ('' if nothing to say).

    """

    goal_id: bytes
    stamp_ns: int
    status: int
    reason: str = ''

    @property
    def terminal(self) -> bool:
        """Return whether the goal has ended (succeeded, canceled or aborted)."""
        return self.status in TERMINAL_STATUSES


class GoalBook:
    """
    The goals of one robot, newest last, at most ``history`` of them.

    Parameters
    ----------
    history : int
        Goals kept (older ones are forgotten; an action server keeps ended goals for a while
        for the same reason: late joiners see how the recent ones ended).

    """

    def __init__(self, history: int = 20) -> None:
        if not (isinstance(history, int) and history >= 1):
            raise InvalidInputError(f'history must be a positive int, got {history!r}')
        self._history = history
        self._goals: dict[bytes, GoalRecord] = {}
        self._last_stamp_ns = -1

    def __len__(self) -> int:
        """Return the number of goals kept."""
        return len(self._goals)

    def records(self) -> list[GoalRecord]:
        """Return the goals kept, oldest first."""
        return list(self._goals.values())

    def get(self, goal_id: bytes) -> GoalRecord | None:
        """Return the record of ``goal_id``, if kept."""
        return self._goals.get(bytes(goal_id))

    def add(self, stamp_ns: int, event: GoalEvent = GoalEvent.ACCEPTED,
            reason: str = '') -> GoalRecord:
        """
        Add a new goal with a fresh id, accepted (or rejected) at ``stamp_ns``.

        The stamps of the goals are kept strictly increasing (a clock that stands still or
        steps back gets the last stamp + 1 ns), so that a stamp names one goal.
        """
        if event not in (GoalEvent.ACCEPTED, GoalEvent.REJECTED):
            raise InvalidInputError(f'a new goal is accepted or rejected, not {event!r}')
        stamp = max(int(stamp_ns), self._last_stamp_ns + 1)
        self._last_stamp_ns = stamp
        record = GoalRecord(new_goal_id(), stamp, EVENT_STATUS[event], reason)
        self._goals[record.goal_id] = record
        while len(self._goals) > self._history:
            del self._goals[next(iter(self._goals))]
        return record

    def apply(self, goal_id: bytes, event: GoalEvent, reason: str = '') -> GoalRecord | None:
        """
        Apply a transition; return the changed record, or None if nothing changed.

        Unknown goals, ended goals and repeated events change nothing; ``accepted`` and
        ``rejected`` only come from :meth:`add`.
        """
        record = self._goals.get(bytes(goal_id))
        event = GoalEvent(event)
        if record is None or record.terminal or event in (GoalEvent.ACCEPTED,
                                                          GoalEvent.REJECTED):
            return None
        status = EVENT_STATUS[event]
        if status == record.status:
            return None
        record = replace(record, status=status, reason=reason)
        self._goals[record.goal_id] = record
        return record

    def active(self) -> list[GoalRecord]:
        """Return the goals not yet ended, oldest first."""
        return [r for r in self._goals.values() if not r.terminal]


class DuplicateDeliveries:
    """
    Tell a goal message's first delivery from its repeats within a time window.

    A sender that cannot know when it has been matched repeats its goal (``ros2 topic pub
    --times 5``); a sender may retry a goal it got no answer for; a reliable writer matched
    again after discovery lost it may deliver its history again. Each is the same message
    again within seconds: the first delivery is acted on, an equal message within
    ``window_ns`` of it is a duplicate. Equal means equal keys (path_input's: the topic, the
    header and every pose, stamp included: a sender that stamps its goals, ``stamp: now``,
    sends the same target twice on purpose as two goals).

    Parameters
    ----------
    window_ns : int
        How long a delivered message makes an equal one a duplicate [ns].

    """

    def __init__(self, window_ns: int) -> None:
        if not (isinstance(window_ns, int) and window_ns > 0):
            raise InvalidInputError(f'window_ns must be a positive int, got {window_ns!r}')
        self._window_ns = window_ns
        self._seen: dict[Hashable, int] = {}    # key -> time of its first delivery [ns]

    def __len__(self) -> int:
        """Return the messages remembered (delivered within the window)."""
        return len(self._seen)

    def first(self, key: Hashable, now_ns: int) -> bool:
        """
        Return True for a first delivery (to act on), False for a duplicate.

        Parameters
        ----------
        key : hashable
            The message's identity (equal messages, equal keys).
        now_ns : int
            Time of the delivery [ns], on a clock that does not step back.

        """
        self._seen = {k: t for k, t in self._seen.items() if now_ns - t <= self._window_ns}
        if key in self._seen:
            return False
        self._seen[key] = now_ns
        return True
