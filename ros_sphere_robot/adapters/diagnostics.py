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
Diagnostics messages from plain values: one ``DiagnosticStatus`` per node.

The nodes keep their health as plain Python values (a level, a one-line message and ordered
key/value pairs); these pure functions turn them into ``diagnostic_msgs`` messages, in the
shape ``diagnostic_updater`` produces (status name ``'<node name>: <task>'``, values as
strings), so ``rqt_runtime_monitor`` and ``diagnostic_aggregator`` read them unchanged.
"""

from __future__ import annotations

from typing import Any, Iterable, Mapping

from builtin_interfaces.msg import Time
from diagnostic_msgs.msg import DiagnosticArray, DiagnosticStatus, KeyValue
from ros_sphere_robot.core.errors import InvalidInputError

__all__ = ['OK', 'WARN', 'ERROR', 'STALE', 'LEVEL_NAMES', 'format_value', 'status_to_msg',
           'array_to_msg', 'values_from_status']

OK = int.from_bytes(DiagnosticStatus.OK, 'little')
WARN = int.from_bytes(DiagnosticStatus.WARN, 'little')
ERROR = int.from_bytes(DiagnosticStatus.ERROR, 'little')
STALE = int.from_bytes(DiagnosticStatus.STALE, 'little')
LEVEL_NAMES = {OK: 'OK', WARN: 'WARN', ERROR: 'ERROR', STALE: 'STALE'}


def format_value(value: Any) -> str:
    """Format one diagnostic value as a string (floats with 6 significant digits)."""
    if isinstance(value, bool):
        return 'true' if value else 'false'
    if isinstance(value, float):
        return f'{value:.6g}'
    return str(value)


def status_to_msg(name: str, level: int, message: str, values: Mapping[str, Any],
                  hardware_id: str = '') -> DiagnosticStatus:
    """
    Build one ``DiagnosticStatus``.

    Parameters
    ----------
    name : str
        Status name, by convention ``'<fully qualified node name>: <task>'``.
    level : int
        One of :data:`OK`, :data:`WARN`, :data:`ERROR`, :data:`STALE`.
    message : str
        One line a user can act on.
    values : mapping
        Ordered key/value pairs (numbers are formatted by :func:`format_value`).
    hardware_id : str
        Optional hardware identifier (the robot namespace).

    Returns
    -------
    diagnostic_msgs.msg.DiagnosticStatus
        The status message.

    """
    if level not in LEVEL_NAMES:
        raise InvalidInputError(f'diagnostic level must be one of {sorted(LEVEL_NAMES)}, '
                                f'got {level}')
    return DiagnosticStatus(level=bytes([level]), name=name, message=message,
                            hardware_id=hardware_id,
                            values=[KeyValue(key=str(k), value=format_value(v))
                                    for k, v in values.items()])


def array_to_msg(stamp: Time, statuses: Iterable[DiagnosticStatus]) -> DiagnosticArray:
    """Wrap statuses into a ``DiagnosticArray`` stamped ``stamp``."""
    msg = DiagnosticArray(status=list(statuses))
    msg.header.stamp = stamp
    return msg


def values_from_status(status: DiagnosticStatus) -> dict[str, str]:
    """Return the key/value pairs of a status as a dict (for tests and tools)."""
    return {kv.key: kv.value for kv in status.values}
