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
Bag summaries and the rosbag2 metadata: :class:`TopicInfo`, :class:`BagInfo`, metadata.yaml.

The rosbag2 (Jazzy) metadata, version :data:`BAG_VERSION`, goes twice into a bag: into the
``rosbag2`` Metadata record of the MCAP file (key ``serialized_metadata``, the mapping of
:func:`metadata_dict`) and into ``metadata.yaml`` next to the file, which
:func:`write_metadata_yaml` replaces atomically and :func:`read_metadata_yaml` reads back.
"""

from __future__ import annotations

from dataclasses import dataclass, field
import os
from pathlib import Path
from typing import Any, Callable

from ros_sphere_robot.bag.qos import QosProfile
from ros_sphere_robot.bag.yamltext import fast_dump
from ros_sphere_robot.core.errors import BagError
import yaml

__all__ = ['BAG_VERSION', 'TopicInfo', 'BagInfo', 'read_metadata_yaml']

BAG_VERSION = 9
"""rosbag2 metadata version written (Jazzy)."""


@dataclass(frozen=True)
class TopicInfo:
    """
    One topic of a bag.

    Attributes
    ----------
    name : str
        Absolute topic name.
    type : str
        ``pkg/msg/Type``.
    message_count : int
        Messages on the topic.
    offered_qos_profiles : tuple of QosProfile
        The publishers' offered QoS at recording time.
    type_hash : str
        ``RIHS01_...`` (empty when unknown).
    serialization_format : str
        Always ``cdr`` here.

    """

    name: str
    type: str  # noqa: A003 - the rosbag2 key
    message_count: int = 0
    offered_qos_profiles: tuple[QosProfile, ...] = ()
    type_hash: str = ''
    serialization_format: str = 'cdr'


@dataclass(frozen=True)
class BagInfo:
    """
    Summary of a bag.

    Attributes
    ----------
    path : Path
        The bag directory (or the bare ``.mcap`` file's directory).
    files : tuple of Path
        The MCAP files.
    starting_time_ns, duration_ns : int
        First log time and span of log times [ns].
    message_count : int
        Messages in the bag.
    topics : tuple of TopicInfo
        In channel order.
    complete : bool
        False when the file has no summary (writer killed): counts then come from a scan.
    ros_distro : str
        From the metadata (empty if none).
    custom_data : dict
        rosbag2 ``custom_data``.

    """

    path: Path
    files: tuple[Path, ...]
    starting_time_ns: int
    duration_ns: int
    message_count: int
    topics: tuple[TopicInfo, ...]
    complete: bool = True
    ros_distro: str = ''
    custom_data: dict[str, str] = field(default_factory=dict)

    def topic(self, name: str) -> TopicInfo:
        """Look up one topic by name (``KeyError`` if absent)."""
        for t in self.topics:
            if t.name == name:
                return t
        raise KeyError(name)

    @property
    def end_time_ns(self) -> int:
        """Last log time [ns]."""
        return self.starting_time_ns + self.duration_ns


def topic_metadata(t: TopicInfo) -> dict[str, Any]:
    """Return the ``topic_metadata`` mapping of one topic in the rosbag2 metadata."""
    return {'name': t.name, 'type': t.type, 'serialization_format': t.serialization_format,
            'offered_qos_profiles': [p.to_dict() for p in t.offered_qos_profiles],
            'type_description_hash': t.type_hash}


def metadata_dict(info: BagInfo,
                  render_topic: Callable[[TopicInfo], Any] = topic_metadata
                  ) -> dict[str, Any]:
    """
    Return the rosbag2 (version 9) metadata mapping of a bag.

    Parameters
    ----------
    info : BagInfo
        The bag's summary.
    render_topic : callable, optional
        ``render_topic(topic)``: the ``topic_metadata`` value of one topic (default
        :func:`topic_metadata`; the writer passes its topics' YAML emitted once).

    Returns
    -------
    dict
        The ``rosbag2_bagfile_information`` mapping.

    """
    topics = [{'topic_metadata': render_topic(t), 'message_count': t.message_count}
              for t in info.topics]
    start = {'nanoseconds_since_epoch': info.starting_time_ns}
    duration = {'nanoseconds': info.duration_ns}
    return {
        'version': BAG_VERSION, 'storage_identifier': 'mcap', 'duration': duration,
        'starting_time': start, 'message_count': info.message_count,
        'topics_with_message_count': topics, 'compression_format': '', 'compression_mode': '',
        'relative_file_paths': [f.name for f in info.files],
        'files': [{'path': f.name, 'starting_time': start, 'duration': duration,
                   'message_count': info.message_count} for f in info.files],
        'custom_data': dict(info.custom_data), 'ros_distro': info.ros_distro,
    }


def write_metadata_yaml(info: BagInfo,
                        render_topic: Callable[[TopicInfo], Any] = topic_metadata) -> None:
    """
    Write ``metadata.yaml`` into the bag directory ``info.path``, replacing it atomically.

    The text goes to a temporary file first, which ``os.replace`` then renames: a reader (or a
    crash) never meets a half-written file. ``render_topic`` is as in :func:`metadata_dict`.
    """
    text = fast_dump({'rosbag2_bagfile_information': metadata_dict(info, render_topic)})
    target = info.path / 'metadata.yaml'
    tmp = target.with_suffix('.yaml.tmp')
    tmp.write_text(text)
    os.replace(tmp, target)


def read_metadata_yaml(bag_dir: str | Path) -> dict[str, Any]:
    """Return the ``rosbag2_bagfile_information`` mapping of a bag directory's metadata.yaml."""
    meta = Path(bag_dir) / 'metadata.yaml'
    try:
        data = yaml.safe_load(meta.read_text())
        return dict(data['rosbag2_bagfile_information'])
    except (OSError, yaml.YAMLError, KeyError, TypeError) as exc:
        raise BagError(f'cannot read {meta}: {exc}') from exc
