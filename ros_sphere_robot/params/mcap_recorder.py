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
Parameters of the mcap_recorder node: :class:`RecorderParams` (no prefix, all read-only).

Its command-line options (``mcap_recorder --help``) set the same parameters.
"""

from __future__ import annotations

from dataclasses import dataclass

from ros_sphere_robot.core.parameters import check_fields, param

__all__ = ['RecorderParams']


@dataclass(frozen=True)
class RecorderParams:
    """Parameters of the recorder (read-only: fixed for one bag)."""

    topics: str = param(
        '*, /clock', unit='-', read_only=True,
        description='Comma-separated topic patterns to record (fnmatch; relative ones are '
                    'under the node namespace, so * is every topic of this robot)')
    exclude: str = param(
        '/rosout, /parameter_events, */_action/*', unit='-', read_only=True,
        description='Comma-separated topic patterns never recorded (win over topics)')
    output_dir: str = param('.', unit='-', read_only=True,
                            description='Directory in which a new bag directory is created')
    bag_name: str = param('', unit='-', read_only=True,
                          description='Exact bag directory (must not exist); empty: a new '
                                      'time-stamped name under output_dir')
    bag_prefix: str = param('rosbag2', unit='-', read_only=True,
                            description='Prefix of time-stamped bag names')
    bag_subdir: str = param('', unit='-', read_only=True,
                            description="The bag's directory inside the new time-stamped "
                                        "directory (e.g. 'bag', as run_stack lays out a run); "
                                        'empty: the time-stamped directory is the bag')
    chunk_size: int = param(256 * 1024, unit='B', low=1024, high=1 << 30, read_only=True,
                            description='A chunk is closed and flushed once this large')
    flush_interval_s: float = param(0.5, unit='s', low=0.05, high=60.0, read_only=True,
                                    description='The open chunk is closed and flushed this '
                                                'often (bounds what a crash loses)')
    compression: str = param('zstd', unit='-', read_only=True, choices=('none', 'zstd', 'lz4'),
                             description='Chunk compression')
    fsync: bool = param(False, unit='-', read_only=True,
                        description='fsync on every flush (survives power loss)')
    discovery_period_s: float = param(0.5, unit='s', low=0.05, high=60.0, read_only=True,
                                      description='How often the graph is searched for new '
                                                  'topics')
    queue_depth: int = param(1000, unit='-', low=1, high=100000, read_only=True,
                             description='Subscription history depth (keep_last)')
    take_period_s: float = param(0.02, unit='s', low=0.001, high=1.0, read_only=True,
                                 description='On wall-clock time, how often the queued '
                                             'messages are taken and written (queue_depth '
                                             'must hold one period of every topic)')

    def __post_init__(self) -> None:
        check_fields(self)

    @property
    def topic_patterns(self) -> list[str]:
        """Return the ``topics`` patterns as a list."""
        return _split(self.topics)

    @property
    def exclude_patterns(self) -> list[str]:
        """Return the ``exclude`` patterns as a list."""
        return _split(self.exclude)


def _split(text: str) -> list[str]:
    return [t.strip() for t in text.split(',') if t.strip()]
