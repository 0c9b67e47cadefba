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
Rosbag2-compatible MCAP bags without ROS: writing, reading, recovery, playback schedule.

A bag is written the way rosbag2 (Jazzy) with its MCAP storage plugin writes one (profile
``ros2``, ``ros2msg`` schemas, ``cdr`` channels with ``offered_qos_profiles`` and
``topic_type_hash`` metadata, a Statistics record, a ``rosbag2`` Metadata record and
``metadata.yaml`` version 9), so that ``ros2 bag info/play``, Foxglove, ``rosbags`` and the
``mcap`` tools read it. Messages are stored as raw CDR bytes. Message definitions and type
hashes are read from the installed interface packages along ``AMENT_PREFIX_PATH``: the
package imports no ROS module (only ``mcap``, ``mcap_ros2``, PyYAML, the standard library and
:mod:`ros_sphere_robot.core`).

Modules
-------
qos
    :class:`QosProfile` and the ``offered_qos_profiles`` YAML.
typelib
    :class:`TypeLibrary`: ``.msg`` schemas and RIHS01 hashes along ``AMENT_PREFIX_PATH``.
metadata
    :class:`TopicInfo`, :class:`BagInfo` and ``metadata.yaml``.
writer
    :class:`BagWriter` (chunks, flushes, the file lock) and :func:`new_bag_dir`.
reader
    :func:`read_bag_info`, :func:`iter_messages`, :func:`iter_decoded`, also of unfinished
    bags, up to their last flushed chunk.
recovery
    :func:`bag_in_use`, :func:`recover_bag`, :func:`open_bag`, :func:`recover_abandoned_bags`.
playback
    :func:`playback_events`: the timing of a replay.
topics
    :func:`topic_selected`, :func:`remap_topic`: recorder patterns and player remaps.
yamltext
    The YAML emitters of the metadata (internal).

Every public name of these modules is importable from the package itself, as is
:class:`~ros_sphere_robot.core.errors.BagError`, which they raise.
"""

from ros_sphere_robot.bag.metadata import BAG_VERSION, BagInfo, read_metadata_yaml, TopicInfo
from ros_sphere_robot.bag.playback import playback_events, PlaybackEvent
from ros_sphere_robot.bag.qos import INFINITE_NS, parse_qos_yaml, qos_yaml, QosProfile
from ros_sphere_robot.bag.reader import (iter_decoded, iter_messages, RawMessage, read_bag_info,
                                         resolve_bag_file)
from ros_sphere_robot.bag.recovery import (bag_in_use, open_bag, OpenedBag,
                                           recover_abandoned_bags, recover_bag)
from ros_sphere_robot.bag.topics import expand_pattern, remap_topic, topic_selected
from ros_sphere_robot.bag.typelib import full_type_name, TypeLibrary
from ros_sphere_robot.bag.writer import BagWriter, BagWriterOptions, new_bag_dir
from ros_sphere_robot.core.errors import BagError

__all__ = ['BAG_VERSION', 'INFINITE_NS', 'BagError', 'QosProfile', 'TypeLibrary',
           'BagWriterOptions', 'BagWriter', 'TopicInfo', 'BagInfo', 'RawMessage',
           'new_bag_dir', 'resolve_bag_file', 'read_bag_info', 'iter_messages',
           'iter_decoded', 'recover_bag', 'recover_abandoned_bags', 'bag_in_use', 'OpenedBag',
           'open_bag',
           'read_metadata_yaml', 'qos_yaml',
           'parse_qos_yaml', 'PlaybackEvent', 'playback_events', 'expand_pattern',
           'topic_selected', 'full_type_name', 'remap_topic']
