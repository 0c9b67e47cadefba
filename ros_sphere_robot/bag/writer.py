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
The rosbag2-compatible MCAP bag writer: :class:`BagWriter`, its options, new bag directories.

A bag is written the way rosbag2 (Jazzy) with its MCAP storage plugin writes one, so that
``ros2 bag info/play``, Foxglove, ``rosbags`` and the ``mcap`` tools read it:

* MCAP header profile ``ros2``; chunked, with message indexes and a summary holding a
  Statistics record (rosbag2 requires it).
* One schema per message type: name ``pkg/msg/Type``, encoding ``ros2msg``, data = the schema
  text of :class:`~ros_sphere_robot.bag.typelib.TypeLibrary` (the type's ``.msg`` and its
  dependencies').
* One channel per topic: absolute topic name, message encoding ``cdr``, metadata
  ``offered_qos_profiles`` (YAML, rosbag2 version-9 strings) and ``topic_type_hash``
  (``RIHS01_...``).
* A ``rosbag2`` Metadata record (key ``serialized_metadata``) and, next to the file,
  ``metadata.yaml`` version 9 (:mod:`ros_sphere_robot.bag.metadata`). The bag directory is
  ``name/name_0.mcap`` + ``name/metadata.yaml``.

Messages are stored as raw CDR bytes; ``log_time`` is the receive time [ns] and
``publish_time`` the publisher's source time [ns] when known.

Crash safety: chunks are closed when they exceed ``chunk_size`` bytes and whenever
:meth:`BagWriter.flush_if_due` finds ``flush_interval_s`` elapsed, and each closed chunk is
flushed to the OS; each flush also rewrites ``metadata.yaml`` (atomically) with the counts so
far. The writer holds an exclusive ``flock`` on its file, which the kernel drops when the
process dies: that is how :mod:`ros_sphere_robot.bag.recovery` tells a live recording from an
abandoned one.
"""

from __future__ import annotations

from collections import defaultdict
from dataclasses import dataclass
import datetime as _dt
import fcntl
import os
from pathlib import Path
from typing import Mapping, Sequence

from mcap.writer import CompressionType, Writer
from ros_sphere_robot.bag.metadata import (BagInfo, metadata_dict, topic_metadata, TopicInfo,
                                           write_metadata_yaml)
from ros_sphere_robot.bag.qos import qos_yaml, QosProfile
from ros_sphere_robot.bag.typelib import full_type_name, TypeLibrary
from ros_sphere_robot.bag.yamltext import dump, fast_dump, Verbatim
from ros_sphere_robot.core.errors import BagError, InvalidInputError, ParameterError

__all__ = ['BagWriterOptions', 'BagWriter', 'new_bag_dir']

COMPRESSION = {'none': CompressionType.NONE, 'zstd': CompressionType.ZSTD,
               'lz4': CompressionType.LZ4}
"""The MCAP chunk compression of each ``BagWriterOptions.compression`` name."""


@dataclass(frozen=True)
class BagWriterOptions:
    """
    How a bag is chunked, compressed and flushed.

    Attributes
    ----------
    chunk_size : int
        A chunk is closed (and flushed) once it holds more than this [bytes].
    flush_interval_s : float
        :meth:`BagWriter.flush_if_due` closes the open chunk once it is this old [s]; what a
        crash can lose is bounded by this interval plus the caller's polling period.
    compression : str
        Chunk compression: ``none``, ``zstd`` or ``lz4``.
    fsync : bool
        Also ``os.fsync`` on each flush (survives power loss, not only a killed process).
    ros_distro : str
        Written to the metadata.

    """

    chunk_size: int = 256 * 1024
    flush_interval_s: float = 0.5
    compression: str = 'zstd'
    fsync: bool = False
    ros_distro: str = 'jazzy'

    def __post_init__(self) -> None:
        if isinstance(self.chunk_size, bool) or not isinstance(self.chunk_size, int) \
                or not 1024 <= self.chunk_size <= 1 << 30:
            raise ParameterError(f'BagWriterOptions.chunk_size = {self.chunk_size!r} bytes must'
                                 ' be an integer in [1024, 2**30]')
        if not (isinstance(self.flush_interval_s, (int, float))
                and 0.01 <= self.flush_interval_s <= 3600.0):
            raise ParameterError(f'BagWriterOptions.flush_interval_s = {self.flush_interval_s!r}'
                                 ' s must be in [0.01, 3600]')
        if self.compression not in COMPRESSION:
            raise ParameterError(f'BagWriterOptions.compression = {self.compression!r} is not '
                                 f'one of {", ".join(COMPRESSION)}')


def new_bag_dir(parent: str | Path, prefix: str = 'rosbag2',
                now: _dt.datetime | None = None) -> Path:
    """
    Create a new, unique bag directory ``parent/prefix_YYYY_MM_DD-HH_MM_SS[_N]``.

    The directory is created atomically (``mkdir``), so an existing bag is never reused or
    overwritten, even by concurrent recorders.

    Parameters
    ----------
    parent : str or Path
        Where bags go (created if missing).
    prefix : str
        Name prefix (rosbag2 uses ``rosbag2``).
    now : datetime, optional
        The time in the name (default: local time now; an argument for deterministic tests).

    Returns
    -------
    Path
        The created, empty directory.

    """
    parent = Path(parent)
    parent.mkdir(parents=True, exist_ok=True)
    stamp = (now or _dt.datetime.now()).strftime('%Y_%m_%d-%H_%M_%S')
    base = f'{prefix}_{stamp}' if prefix else stamp
    for n in range(10000):
        candidate = parent / (base if n == 0 else f'{base}_{n}')
        try:
            candidate.mkdir()
        except FileExistsError:
            continue
        return candidate
    raise BagError(f'could not create a new bag directory {base}_N under {parent}')


class _DirectFile:
    """
    An unbuffered file for the MCAP writer: every closed chunk reaches the OS at once.

    The writer only writes whole records (a chunk and its indexes at a time), so no buffer is
    needed, and a buffer would hold closed chunks back from a crash-surviving file.

    The file is held with an exclusive ``flock`` while it is open: the kernel drops the lock
    when the process dies, however it dies, so a reader can tell a live recording from a
    killed one (:func:`bag_in_use`).
    """

    def __init__(self, path: Path) -> None:
        self._fd = os.open(path, os.O_WRONLY | os.O_CREAT | os.O_EXCL, 0o644)
        try:
            fcntl.flock(self._fd, fcntl.LOCK_EX | fcntl.LOCK_NB)
        except OSError:
            pass  # no locks on this file system: a live bag then looks like a killed one
        self._pos = 0

    def write(self, data: bytes | memoryview) -> int:
        view = memoryview(data)
        while view:
            n = os.write(self._fd, view)
            view = view[n:]
            self._pos += n
        return len(data)

    def tell(self) -> int:
        return self._pos

    def flush(self) -> None:
        return None

    def fileno(self) -> int:
        return self._fd

    def close(self) -> None:
        if self._fd >= 0:
            os.close(self._fd)
            self._fd = -1


class BagWriter:
    """
    Write a rosbag2 (Jazzy) compatible MCAP bag of raw CDR messages.

    Parameters
    ----------
    bag_dir : str or Path
        The bag directory; created if missing, and must not already hold a bag. The file is
        ``bag_dir/<name>_0.mcap``.
    options : BagWriterOptions, optional
        Chunking, compression and flushing.
    types : TypeLibrary, optional
        Where schemas and hashes come from (default: ``AMENT_PREFIX_PATH``).
    custom_data : mapping of str to str, optional
        rosbag2 ``custom_data``.

    Notes
    -----
    Not thread-safe: call from one thread (a single-threaded executor). ``write`` costs a few
    microseconds; chunks are compressed as they close.

    """

    def __init__(self, bag_dir: str | Path, options: BagWriterOptions | None = None,
                 types: TypeLibrary | None = None,
                 custom_data: Mapping[str, str] | None = None) -> None:
        self.options = options or BagWriterOptions()
        self.path = Path(bag_dir)
        self.path.mkdir(parents=True, exist_ok=True)
        self.file = self.path / f'{self.path.name}_0.mcap'
        if self.file.exists() or (self.path / 'metadata.yaml').exists():
            raise BagError(f'{self.path} already holds a bag; refusing to overwrite it')
        self._types = types or TypeLibrary()
        self._custom = {str(k): str(v) for k, v in (custom_data or {}).items()}
        self._stream = _DirectFile(self.file)
        self._writer = Writer(self._stream, chunk_size=self.options.chunk_size,
                              compression=COMPRESSION[self.options.compression])
        self._writer.start(profile='ros2', library='ros_sphere_robot.bag')
        self._schemas: dict[str, int] = {}
        self._topics: dict[str, int] = {}
        self._infos: dict[int, TopicInfo] = {}
        self._counts: defaultdict[int, int] = defaultdict(int)
        self._start_ns: int | None = None
        self._end_ns = 0
        self._last_flush_ns: int | None = None
        self._flush_interval_ns = int(self.options.flush_interval_s * 1e9)
        self._closed = False
        self._topic_yaml: dict[str, Verbatim] = {}
        self._metadata_state: tuple[int, int] | None = None
        self._write_metadata()

    def __enter__(self) -> BagWriter:
        return self

    def __exit__(self, *exc: object) -> None:
        self.close()

    @property
    def closed(self) -> bool:
        """Whether :meth:`close` has run."""
        return self._closed

    def add_topic(self, name: str, type_name: str, qos: Sequence[QosProfile] = (),
                  type_hash: str | None = None) -> int:
        """
        Register a topic (once; later calls return the same channel id).

        Parameters
        ----------
        name : str
            Absolute topic name (``/robot1/odom``).
        type_name : str
            ``pkg/msg/Type``; its schema is looked up in the :class:`TypeLibrary`.
        qos : sequence of QosProfile
            The publishers' offered QoS (stored for playback).
        type_hash : str, optional
            ``RIHS01_...``; default: from the installed type description.

        Returns
        -------
        int
            The channel id to pass to :meth:`write`.

        Raises
        ------
        BagError
            When the type is not installed, or the topic was added with another type.

        """
        if self._closed:
            raise BagError('the bag is closed')
        if not name.startswith('/'):
            raise InvalidInputError(f'topic name {name!r} must be absolute')
        type_name = full_type_name(type_name)
        if name in self._topics:
            cid = self._topics[name]
            if self._infos[cid].type != type_name:
                raise BagError(f'topic {name} was recorded as {self._infos[cid].type}, '
                               f'not {type_name}')
            return cid
        if type_name not in self._schemas:
            schema = self._types.schema_text(type_name)
            self._schemas[type_name] = self._writer.register_schema(
                type_name, 'ros2msg', schema.encode())
        digest = type_hash if type_hash is not None else self._types.type_hash(type_name)
        metadata = {'offered_qos_profiles': qos_yaml(qos), 'topic_type_hash': digest}
        cid = self._writer.register_channel(name, 'cdr', self._schemas[type_name], metadata)
        self._topics[name] = cid
        self._infos[cid] = TopicInfo(name=name, type=type_name, offered_qos_profiles=tuple(qos),
                                     type_hash=digest)
        return cid

    def channel_id(self, name: str) -> int | None:
        """Return the channel id of a registered topic, or None."""
        return self._topics.get(name)

    def write(self, channel_id: int, data: bytes, log_time_ns: int,
              publish_time_ns: int | None = None) -> None:
        """
        Append one serialized (CDR) message.

        Parameters
        ----------
        channel_id : int
            From :meth:`add_topic`.
        data : bytes
            The CDR payload, as received from a raw subscription.
        log_time_ns : int
            Receive time [ns].
        publish_time_ns : int, optional
            Publisher's source time [ns] (default: ``log_time_ns``).

        """
        count = self._counts[channel_id] + 1
        self._writer.add_message(channel_id, log_time_ns, data,
                                 log_time_ns if publish_time_ns is None else publish_time_ns,
                                 count)
        self._counts[channel_id] = count
        if self._start_ns is None or log_time_ns < self._start_ns:
            self._start_ns = log_time_ns
        if log_time_ns > self._end_ns:
            self._end_ns = log_time_ns

    def flush(self) -> None:
        """
        Close the open chunk, hand everything written so far to the OS, update metadata.yaml.

        ``metadata.yaml`` is rewritten atomically (temporary file, ``os.replace``) with the
        counts so far, every message written being in a closed chunk now: the bag of a killed
        writer says how many messages it holds at least. That costs about 1 ms (each topic's
        part is emitted once; figures in docs/recording.md, "Crashes") and is skipped when
        nothing new was written.
        """
        self._writer.flush()
        if self.options.fsync:
            os.fsync(self._stream.fileno())
        self._write_metadata()

    def _write_metadata(self) -> None:
        state = (self.message_count, len(self._infos))
        if state != self._metadata_state:  # an idle recorder does not rewrite it
            write_metadata_yaml(self.info(), self._rendered_topic)
            self._metadata_state = state

    def _rendered_topic(self, topic: TopicInfo) -> Verbatim:
        text = self._topic_yaml.get(topic.name)
        if text is None:
            text = self._topic_yaml[topic.name] = Verbatim(fast_dump(topic_metadata(topic)))
        return text

    def flush_if_due(self, now_ns: int) -> bool:
        """
        Flush when ``flush_interval_s`` has passed since the last flush.

        Parameters
        ----------
        now_ns : int
            A monotonic time [ns] (the caller's clock; the first call only starts the timer).

        Returns
        -------
        bool
            Whether a flush happened.

        """
        if self._last_flush_ns is None:
            self._last_flush_ns = now_ns
            return False
        if now_ns - self._last_flush_ns < self._flush_interval_ns:
            return False
        self._last_flush_ns = now_ns
        self.flush()
        return True

    @property
    def message_count(self) -> int:
        """Messages written so far."""
        return sum(self._counts.values())

    def info(self) -> BagInfo:
        """Return the bag's summary as written so far."""
        topics = tuple(TopicInfo(name=t.name, type=t.type, message_count=self._counts[cid],
                                 offered_qos_profiles=t.offered_qos_profiles,
                                 type_hash=t.type_hash)
                       for cid, t in self._infos.items())
        start = self._start_ns if self._start_ns is not None else 0
        return BagInfo(path=self.path, files=(self.file,), starting_time_ns=start,
                       duration_ns=(max(self._end_ns - start, 0) if self._start_ns is not None
                                    else 0),
                       message_count=self.message_count, topics=topics, complete=self._closed,
                       ros_distro=self.options.ros_distro, custom_data=dict(self._custom))

    def close(self) -> BagInfo:
        """Write the summary, the ``rosbag2`` metadata record and ``metadata.yaml``; idempotent."""
        if self._closed:
            return self.info()
        self._closed = True
        info = self.info()
        serialized = dump(metadata_dict(info))
        self._writer.add_metadata('rosbag2', {'serialized_metadata': serialized})
        self._writer.finish()
        self._stream.flush()
        if self.options.fsync:
            os.fsync(self._stream.fileno())
        self._stream.close()
        write_metadata_yaml(info)
        return info
