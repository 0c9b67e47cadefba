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
Reading bags without ROS: summaries, raw messages in log-time order, decoded messages.

:func:`read_bag_info`, :func:`iter_messages` and :func:`iter_decoded` take a bag directory or a
bare ``.mcap`` file (:func:`resolve_bag_file`). A complete file is read through its summary and
index; a file without summary (its writer was killed) is scanned chunk by chunk up to its last
complete chunk, so that every flushed message stays readable. Messages are decoded with the
``ros2msg`` schemas stored in the bag (``mcap_ros2``), never with installed message classes.
"""

from __future__ import annotations

from collections import defaultdict
from dataclasses import dataclass
from pathlib import Path
import struct
from typing import Any, BinaryIO, Callable, Iterable, Iterator, Mapping

from mcap.exceptions import McapError
from mcap.reader import NonSeekingReader, SeekingReader
from mcap_ros2.decoder import DecoderFactory
from ros_sphere_robot.bag.metadata import BagInfo, read_metadata_yaml, TopicInfo
from ros_sphere_robot.bag.qos import parse_qos_yaml
from ros_sphere_robot.core.errors import BagError

__all__ = ['RawMessage', 'resolve_bag_file', 'read_bag_info', 'iter_messages', 'iter_decoded']


@dataclass(frozen=True)
class RawMessage:
    """
    One stored message.

    Attributes
    ----------
    topic : str
        Absolute topic name.
    type : str
        ``pkg/msg/Type``.
    log_time_ns, publish_time_ns : int
        Receive and publish times [ns].
    data : bytes
        CDR payload.

    """

    topic: str
    type: str  # noqa: A003 - the rosbag2 key
    log_time_ns: int
    publish_time_ns: int
    data: bytes


def resolve_bag_file(path: str | Path) -> Path:
    """
    Return the MCAP file of a bag given as a directory or a bare ``.mcap`` file.

    Raises
    ------
    BagError
        When no MCAP file is found.

    """
    path = Path(path)
    if path.is_file():
        return path
    if path.is_dir():
        meta = path / 'metadata.yaml'
        if meta.is_file():
            try:
                names = read_metadata_yaml(path)['relative_file_paths']
            except (KeyError, TypeError, BagError):
                names = []
            for name in names:
                candidate = path / Path(name).name
                if candidate.is_file():
                    return candidate
        found = sorted(path.glob('*.mcap'))
        if found:
            return found[0]
    raise BagError(f'no MCAP bag at {path}')


def read_summary(stream: BinaryIO) -> Any:
    """Return the MCAP summary of a file, or None when it has none (writer killed) or is bad."""
    try:
        stream.seek(0)
        return SeekingReader(stream).get_summary()
    except (McapError, ValueError, OSError, EOFError, IndexError, struct.error):
        return None


def scan_chunks(stream: BinaryIO) -> Iterator[tuple[Any, Any, Any]]:
    """Yield (schema, channel, message) of every complete chunk, in file order."""
    stream.seek(0)
    reader = NonSeekingReader(stream)
    try:
        yield from reader.iter_messages(log_time_order=False)
    except (McapError, ValueError, EOFError, IndexError, struct.error):
        # A file cut anywhere (killed writer, full disk) ends at its last complete record.
        return


def _topic_infos(channels: Mapping[int, Any], schemas: Mapping[int, Any],
                 counts: Mapping[int, int]) -> tuple[TopicInfo, ...]:
    out = []
    for cid, ch in sorted(channels.items()):
        schema = schemas.get(ch.schema_id)
        out.append(TopicInfo(
            name=ch.topic, type=schema.name if schema is not None else '',
            message_count=int(counts.get(cid, 0)),
            offered_qos_profiles=parse_qos_yaml(ch.metadata.get('offered_qos_profiles', '')),
            type_hash=ch.metadata.get('topic_type_hash', ''),
            serialization_format=ch.message_encoding))
    return tuple(out)


def read_bag_info(path: str | Path) -> BagInfo:
    """
    Summarise a bag (directory or bare ``.mcap``), from its summary or, if absent, a scan.

    Raises
    ------
    BagError
        When the path holds no readable MCAP file.

    """
    file = resolve_bag_file(path)
    bag_dir = file.parent
    distro, custom = '', {}
    if (bag_dir / 'metadata.yaml').is_file():
        try:
            meta = read_metadata_yaml(bag_dir)
            distro = str(meta.get('ros_distro') or '')
            custom = dict(meta.get('custom_data') or {})
        except BagError:
            pass
    with open(file, 'rb') as stream:
        try:
            SeekingReader(stream)
        except (McapError, ValueError, EOFError) as exc:
            raise BagError(f'{file} is not an MCAP file: {exc}') from exc
        summary = read_summary(stream)
        if summary is not None and summary.statistics is not None:
            st = summary.statistics
            topics = _topic_infos(summary.channels, summary.schemas, st.channel_message_counts)
            start, end, count = st.message_start_time, st.message_end_time, st.message_count
            complete = True
        else:
            channels: dict[int, Any] = {}
            schemas: dict[int, Any] = {}
            counts: defaultdict[int, int] = defaultdict(int)
            start, end, count = 0, 0, 0
            for schema, channel, message in scan_chunks(stream):
                channels[channel.id] = channel
                if schema is not None:
                    schemas[schema.id] = schema
                counts[channel.id] += 1
                start = message.log_time if count == 0 else min(start, message.log_time)
                end = max(end, message.log_time)
                count += 1
            topics = _topic_infos(channels, schemas, counts)
            complete = False
    return BagInfo(path=bag_dir, files=(file,), starting_time_ns=int(start) if count else 0,
                   duration_ns=int(end - start) if count else 0, message_count=int(count),
                   topics=topics, complete=complete, ros_distro=distro, custom_data=custom)


def iter_messages(path: str | Path, topics: Iterable[str] | None = None,
                  start_ns: int | None = None, end_ns: int | None = None
                  ) -> Iterator[RawMessage]:
    """
    Iterate over a bag's messages in log-time order.

    A complete file is read through its index; a file without summary (writer killed) is
    scanned chunk by chunk (each chunk is sorted by log time), up to its last complete chunk.

    Parameters
    ----------
    path : str or Path
        Bag directory or ``.mcap`` file.
    topics : iterable of str, optional
        Only these topics (default: all).
    start_ns, end_ns : int, optional
        Log-time window [ns], start inclusive, end exclusive.

    Yields
    ------
    RawMessage

    """
    file = resolve_bag_file(path)
    wanted = None if topics is None else set(topics)
    with open(file, 'rb') as stream:
        summary = read_summary(stream)
        if summary is not None and summary.chunk_indexes:
            stream.seek(0)
            reader = SeekingReader(stream)
            source = reader.iter_messages(topics=None if wanted is None else list(wanted),
                                          starting_at=start_ns, ending_before=end_ns,
                                          log_time_order=True)
            for schema, channel, message in source:
                yield RawMessage(channel.topic, schema.name if schema else '', message.log_time,
                                 message.publish_time, message.data)
            return
        for schema, channel, message in scan_chunks(stream):
            if wanted is not None and channel.topic not in wanted:
                continue
            if start_ns is not None and message.log_time < start_ns:
                continue
            if end_ns is not None and message.log_time >= end_ns:
                continue
            yield RawMessage(channel.topic, schema.name if schema else '', message.log_time,
                             message.publish_time, message.data)


def iter_decoded(path: str | Path, topics: Iterable[str] | None = None,
                 decode: Callable[[str, str, bytes], Any] | None = None
                 ) -> Iterator[tuple[RawMessage, Any]]:
    """
    Iterate over ``(raw, decoded)`` pairs, decoding with the stored ``ros2msg`` schemas.

    Parameters
    ----------
    path : str or Path
        Bag directory or ``.mcap`` file.
    topics : iterable of str, optional
        Only these topics.
    decode : callable, optional
        ``decode(type_name, schema_text, data) -> object``. Default: the ``mcap_ros2``
        dynamic decoder (ROS-free, attribute access like message objects).

    Yields
    ------
    tuple of RawMessage and object

    """
    file = resolve_bag_file(path)
    schemas: dict[str, Any] = {}
    with open(file, 'rb') as stream:
        summary = read_summary(stream)
        if summary is not None:
            schemas = {s.name: s for s in summary.schemas.values()}
        else:
            for schema, _, _ in scan_chunks(stream):
                if schema is not None and schema.name not in schemas:
                    schemas[schema.name] = schema
    factory = DecoderFactory()
    decoders: dict[str, Callable[[bytes], Any]] = {}
    for raw in iter_messages(file, topics):
        if decode is not None:
            schema = schemas.get(raw.type)
            yield raw, decode(raw.type, schema.data.decode() if schema else '', raw.data)
            continue
        fn = decoders.get(raw.type)
        if fn is None:
            made = factory.decoder_for('cdr', schemas.get(raw.type))
            if made is None:
                raise BagError(f'no ros2msg schema to decode {raw.type} on {raw.topic}')
            fn = decoders[raw.type] = made
        yield raw, fn(raw.data)
