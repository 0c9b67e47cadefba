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
Rosbag2-compatible MCAP bags: writer, readers and metadata, without ROS.

A bag is written the way rosbag2 (Jazzy) with its MCAP storage plugin writes one, so that
``ros2 bag info/play``, Foxglove, ``rosbags`` and the ``mcap`` tools read it:

* MCAP header profile ``ros2``; chunked, with message indexes and a summary holding a
  Statistics record (rosbag2 requires it).
* One schema per message type: name ``pkg/msg/Type``, encoding ``ros2msg``, data = the type's
  ``.msg`` text followed, for each dependency (depth first, each once, in sorted order as
  rosbag2's ``LocalMessageDefinitionSource`` does), by a line of 80 ``=``, a line
  ``MSG: pkg/Type`` and that type's text.
* One channel per topic: absolute topic name, message encoding ``cdr``, metadata
  ``offered_qos_profiles`` (YAML, rosbag2 version-9 strings) and ``topic_type_hash``
  (``RIHS01_...``).
* A ``rosbag2`` Metadata record (key ``serialized_metadata``) and, next to the file,
  ``metadata.yaml`` version 9. The bag directory is ``name/name_0.mcap`` + ``name/metadata.yaml``.

Messages are stored as raw CDR bytes; ``log_time`` is the receive time [ns] and
``publish_time`` the publisher's source time [ns] when known.

Crash safety: chunks are closed when they exceed ``chunk_size`` bytes and whenever
:meth:`BagWriter.flush_if_due` finds ``flush_interval_s`` elapsed, and each closed chunk is
flushed to the OS; each flush also rewrites ``metadata.yaml`` (atomically) with the counts so
far. A writer killed before :meth:`BagWriter.close` leaves a file without a summary:
:func:`read_bag_info` and :func:`iter_messages` still read every flushed chunk,
:func:`recover_bag` rewrites it into a complete bag, and :func:`open_bag` does that on open
when no live writer holds the file (the writer keeps an ``flock`` on it, which the kernel drops
when the process dies) and the bag is writable.

Message definitions and type hashes are read from the installed interface packages
(``share/<pkg>/msg/<Type>.msg`` and ``.json``) along ``AMENT_PREFIX_PATH`` by
:class:`TypeLibrary`; the module only reads files and environment variables.
"""

from __future__ import annotations

from collections import defaultdict
from dataclasses import dataclass, field
import datetime as _dt
import fcntl
import fnmatch
import json
import math
import os
from pathlib import Path
import re
import struct
from typing import Any, BinaryIO, Callable, Iterable, Iterator, Mapping, Sequence

from mcap.exceptions import McapError
from mcap.reader import NonSeekingReader, SeekingReader
from mcap.writer import CompressionType, Writer
from mcap_ros2.decoder import DecoderFactory
from ros_sphere_robot.core.errors import InvalidInputError, ParameterError, SphereRobotError
import yaml

__all__ = ['BAG_VERSION', 'INFINITE_NS', 'BagError', 'QosProfile', 'TypeLibrary',
           'BagWriterOptions', 'BagWriter', 'TopicInfo', 'BagInfo', 'RawMessage',
           'new_bag_dir', 'resolve_bag_file', 'read_bag_info', 'iter_messages',
           'iter_decoded', 'recover_bag', 'recover_abandoned_bags', 'bag_in_use', 'OpenedBag',
           'open_bag',
           'read_metadata_yaml', 'qos_yaml',
           'parse_qos_yaml', 'PlaybackEvent', 'playback_events', 'expand_pattern',
           'topic_selected', 'full_type_name', 'remap_topic']

BAG_VERSION = 9
"""rosbag2 metadata version written (Jazzy)."""

INFINITE_NS = 9223372036854775807
"""rmw's infinite duration, {sec: 9223372036, nsec: 854775807}, in nanoseconds."""

_SEPARATOR = '=' * 80
_PRIMITIVES = frozenset({'bool', 'byte', 'char', 'float32', 'float64', 'int8', 'uint8',
                         'int16', 'uint16', 'int32', 'uint32', 'int64', 'uint64', 'string',
                         'wstring'})
# The same field-type pattern rosbag2's LocalMessageDefinitionSource uses.
_FIELD_TYPE = re.compile(r'(?:^|\n)\s*([a-zA-Z0-9_/]+)(?:\[[^\]]*\])?\s+')
_COMPRESSION = {'none': CompressionType.NONE, 'zstd': CompressionType.ZSTD,
                'lz4': CompressionType.LZ4}


class BagError(SphereRobotError, OSError):
    """A bag cannot be created, found, or read (missing file, bad metadata, not MCAP)."""


class _Dumper(yaml.SafeDumper):
    """Plain YAML without anchors and aliases (repeated mappings are written out)."""

    def ignore_aliases(self, data: Any) -> bool:
        return True


def _dump(data: Any) -> str:
    return yaml.dump(data, Dumper=_Dumper, sort_keys=False, default_flow_style=False)


_PLAIN_KEY = re.compile(r'[A-Za-z_][A-Za-z0-9_]*\Z')
# Words YAML 1.1 reads as booleans or null: such keys are quoted too.
_KEYWORDS = frozenset({'y', 'n', 'yes', 'no', 'on', 'off', 'true', 'false', 'null'})


class _Verbatim(str):
    """A mapping already emitted by :func:`_fast_dump` (its lines, unindented)."""


def _yaml_leaf(value: Any) -> str:
    if isinstance(value, bool):
        return 'true' if value else 'false'
    if isinstance(value, int):
        return str(value)
    if isinstance(value, float):
        if value != value:
            return '.nan'
        if value in (math.inf, -math.inf):
            return '.inf' if value > 0 else '-.inf'
        text = repr(value)
        # YAML 1.1 (PyYAML) reads 1e-05 as a string: a float needs its dot.
        return text.replace('e', '.0e') if 'e' in text and '.' not in text else text
    if value is None:
        return 'null'
    if isinstance(value, Mapping):
        return '{}'
    if isinstance(value, (list, tuple)):
        return '[]'
    # A JSON string is a valid YAML double-quoted scalar, escapes included.
    return json.dumps(str(value), ensure_ascii=False)


def _fast_dump(data: Mapping[str, Any]) -> str:
    """
    Emit block-style YAML of plain data (mappings, sequences, str, int, float, bool, None).

    Once parsed, the same document as :func:`_dump` (every string double-quoted), at a fraction
    of the cost: PyYAML's emitter takes tens of milliseconds for the metadata of a dozen
    topics, too long to rewrite ``metadata.yaml`` at every flush. A :class:`_Verbatim` value is
    a mapping emitted before (the writer keeps each topic's), indented into place.
    """
    lines: list[str] = []

    def block(node: Any, pad: str) -> None:
        if isinstance(node, Mapping):
            for key, value in node.items():
                name = str(key)
                if not _PLAIN_KEY.match(name) or name.lower() in _KEYWORDS:
                    name = json.dumps(name, ensure_ascii=False)
                if isinstance(value, _Verbatim) and value:
                    inner = pad + '  '
                    lines.append(f'{pad}{name}:')
                    lines.append(inner + value.rstrip('\n').replace('\n', '\n' + inner))
                elif isinstance(value, (Mapping, list, tuple)) and value:
                    lines.append(f'{pad}{name}:')
                    block(value, pad + '  ' if isinstance(value, Mapping) else pad)
                else:
                    lines.append(f'{pad}{name}: {_yaml_leaf(value)}')
            return
        for item in node:
            if isinstance(item, (Mapping, list, tuple)) and item:
                first = len(lines)
                block(item, pad + '  ')
                lines[first] = f'{pad}- {lines[first][len(pad) + 2:]}'
            else:
                lines.append(f'{pad}- {_yaml_leaf(item)}')

    block(data, '')
    return '\n'.join(lines) + '\n'


# --------------------------------------------------------------------------- QoS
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
    return _dump([p.to_dict() for p in profiles])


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


# --------------------------------------------------------------------------- types
def _split_type(type_name: str) -> tuple[str, str, str]:
    parts = type_name.strip().split('/')
    if len(parts) == 2:
        return parts[0], 'msg', parts[1]
    if len(parts) == 3:
        return parts[0], parts[1], parts[2]
    raise InvalidInputError(f'message type {type_name!r} is not of the form pkg/msg/Type')


def full_type_name(type_name: str) -> str:
    """Return ``pkg/msg/Type`` for ``pkg/Type`` or ``pkg/msg/Type``."""
    pkg, ns, name = _split_type(type_name)
    return f'{pkg}/{ns}/{name}'


class TypeLibrary:
    """
    Message definitions and RIHS01 type hashes of the installed interface packages.

    Parameters
    ----------
    prefixes : sequence of str or Path, optional
        Install prefixes searched in order for ``share/<pkg>/<ns>/<Type>.msg|.json``.
        Default: the ``AMENT_PREFIX_PATH`` environment variable.

    """

    def __init__(self, prefixes: Sequence[str | Path] | None = None) -> None:
        if prefixes is None:
            prefixes = [p for p in os.environ.get('AMENT_PREFIX_PATH', '').split(os.pathsep)
                        if p]
        self._prefixes = [Path(p) for p in prefixes]
        self._texts: dict[str, str] = {}
        self._hashes: dict[str, str] = {}
        self._schemas: dict[str, str] = {}

    def _find(self, type_name: str, ext: str) -> Path:
        pkg, ns, name = _split_type(type_name)
        for prefix in self._prefixes:
            candidate = prefix / 'share' / pkg / ns / f'{name}{ext}'
            if candidate.is_file():
                return candidate
        raise BagError(f'no {ext} definition of {type_name} under share/{pkg}/{ns} in any of '
                       f'the prefixes {[str(p) for p in self._prefixes]} (AMENT_PREFIX_PATH)')

    def msg_text(self, type_name: str) -> str:
        """Return the verbatim ``.msg`` text of one type (``pkg/Type`` or ``pkg/msg/Type``)."""
        key = full_type_name(type_name)
        if key not in self._texts:
            self._texts[key] = self._find(key, '.msg').read_text()
        return self._texts[key]

    @staticmethod
    def dependencies(text: str, package: str) -> list[str]:
        """Return the sorted ``pkg/Type`` names of the non-primitive fields of a ``.msg`` text."""
        deps = set()
        for match in _FIELD_TYPE.finditer(text):
            name = match.group(1)
            if name in _PRIMITIVES:
                continue
            deps.add(name if '/' in name else f'{package}/{name}')
        return sorted(deps)

    def schema_text(self, type_name: str) -> str:
        """
        Return the ``ros2msg`` schema of a type with its dependencies, as rosbag2 writes it.

        Raises
        ------
        BagError
            When the type or one of its dependencies is not installed.

        """
        key = full_type_name(type_name)
        if key in self._schemas:
            return self._schemas[key]
        seen: set[str] = set()

        def append(name: str, depth: int) -> str:
            if depth <= 0:
                raise BagError(f'message definition of {key} nests too deeply')
            text = self.msg_text(name)
            out = text
            for dep in self.dependencies(text, _split_type(name)[0]):
                if dep not in seen:
                    seen.add(dep)
                    out += f'\n{_SEPARATOR}\nMSG: {dep}\n' + append(dep, depth - 1)
            return out

        self._schemas[key] = append(key, 50)
        return self._schemas[key]

    def type_hash(self, type_name: str) -> str:
        """Return the ``RIHS01_...`` type description hash of a type (from its ``.json``)."""
        key = full_type_name(type_name)
        if key not in self._hashes:
            data = json.loads(self._find(key, '.json').read_text())
            for entry in data.get('type_hashes', []):
                if entry.get('type_name') == key:
                    self._hashes[key] = entry['hash_string']
                    break
            else:
                raise BagError(f'no type hash of {key} in its type description file')
        return self._hashes[key]


# --------------------------------------------------------------------------- writing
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
        if self.compression not in _COMPRESSION:
            raise ParameterError(f'BagWriterOptions.compression = {self.compression!r} is not '
                                 f'one of {", ".join(_COMPRESSION)}')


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


def _topic_metadata(t: TopicInfo) -> dict[str, Any]:
    return {'name': t.name, 'type': t.type, 'serialization_format': t.serialization_format,
            'offered_qos_profiles': [p.to_dict() for p in t.offered_qos_profiles],
            'type_description_hash': t.type_hash}


def _metadata_dict(info: BagInfo,
                   topic_metadata: Callable[[TopicInfo], Any] = _topic_metadata
                   ) -> dict[str, Any]:
    topics = [{'topic_metadata': topic_metadata(t), 'message_count': t.message_count}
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


def _write_metadata_yaml(info: BagInfo,
                         topic_metadata: Callable[[TopicInfo], Any] = _topic_metadata) -> None:
    text = _fast_dump({'rosbag2_bagfile_information': _metadata_dict(info, topic_metadata)})
    target = info.path / 'metadata.yaml'
    tmp = target.with_suffix('.yaml.tmp')
    tmp.write_text(text)
    os.replace(tmp, target)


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
                              compression=_COMPRESSION[self.options.compression])
        self._writer.start(profile='ros2', library='ros_sphere_robot.core.recording')
        self._schemas: dict[str, int] = {}
        self._topics: dict[str, int] = {}
        self._infos: dict[int, TopicInfo] = {}
        self._counts: defaultdict[int, int] = defaultdict(int)
        self._start_ns: int | None = None
        self._end_ns = 0
        self._last_flush_ns: int | None = None
        self._flush_interval_ns = int(self.options.flush_interval_s * 1e9)
        self._closed = False
        self._topic_yaml: dict[str, _Verbatim] = {}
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
            _write_metadata_yaml(self.info(), self._rendered_topic)
            self._metadata_state = state

    def _rendered_topic(self, topic: TopicInfo) -> _Verbatim:
        text = self._topic_yaml.get(topic.name)
        if text is None:
            text = self._topic_yaml[topic.name] = _Verbatim(_fast_dump(_topic_metadata(topic)))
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
        serialized = _dump(_metadata_dict(info))
        self._writer.add_metadata('rosbag2', {'serialized_metadata': serialized})
        self._writer.finish()
        self._stream.flush()
        if self.options.fsync:
            os.fsync(self._stream.fileno())
        self._stream.close()
        _write_metadata_yaml(info)
        return info


# --------------------------------------------------------------------------- reading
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


def read_metadata_yaml(bag_dir: str | Path) -> dict[str, Any]:
    """Return the ``rosbag2_bagfile_information`` mapping of a bag directory's metadata.yaml."""
    meta = Path(bag_dir) / 'metadata.yaml'
    try:
        data = yaml.safe_load(meta.read_text())
        return dict(data['rosbag2_bagfile_information'])
    except (OSError, yaml.YAMLError, KeyError, TypeError) as exc:
        raise BagError(f'cannot read {meta}: {exc}') from exc


def _summary(stream: BinaryIO) -> Any:
    try:
        stream.seek(0)
        return SeekingReader(stream).get_summary()
    except (McapError, ValueError, OSError, EOFError, IndexError, struct.error):
        return None


def _scan(stream: BinaryIO) -> Iterator[tuple[Any, Any, Any]]:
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
        summary = _summary(stream)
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
            for schema, channel, message in _scan(stream):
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
        summary = _summary(stream)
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
        for schema, channel, message in _scan(stream):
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
        summary = _summary(stream)
        if summary is not None:
            schemas = {s.name: s for s in summary.schemas.values()}
        else:
            for schema, _, _ in _scan(stream):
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


def recover_bag(path: str | Path, options: BagWriterOptions | None = None) -> BagInfo:
    """
    Rewrite a bag whose writer was killed into a complete one (like ``ros2 bag reindex``).

    Every message of every complete chunk is kept, with its channel metadata; the incomplete
    tail is dropped. The original file is replaced only after the new one is finished. A
    complete bag is left untouched (a missing metadata.yaml is written from its summary). A
    bag that a live writer holds (:func:`bag_in_use`) is refused, and so is a read-only one.

    Parameters
    ----------
    path : str or Path
        The bag directory (or its ``.mcap`` file).
    options : BagWriterOptions, optional
        For the rewritten file.

    Returns
    -------
    BagInfo
        Of the recovered bag.

    Raises
    ------
    BagError
        When the path holds no MCAP file, a live writer holds it, or it cannot be rewritten
        (read-only); ``OSError`` when writing fails (full disk).

    """
    file = resolve_bag_file(path)
    with open(file, 'rb') as held:
        if not _try_lock(held.fileno(), fcntl.LOCK_EX):
            raise BagError(f'{file} is being written (a live recorder holds it): not rewritten')
        return _recover_locked(file, options)


def _recover_locked(file: Path, options: BagWriterOptions | None) -> BagInfo:
    info = read_bag_info(file)
    bag_dir = file.parent
    in_bag_dir = file.name == f'{bag_dir.name}_0.mcap'
    if info.complete:
        if in_bag_dir and not (bag_dir / 'metadata.yaml').exists():
            _write_metadata_yaml(info)
        return info
    if not os.access(bag_dir, os.W_OK) or not os.access(file, os.W_OK):
        raise BagError(f'{file} is read-only: not rewritten')
    opts = options or BagWriterOptions()
    tmp = file.with_name(file.name + '.recovering')
    if tmp.exists():
        tmp.unlink()
    with open(file, 'rb') as src, open(tmp, 'xb') as dst:
        writer = Writer(dst, chunk_size=opts.chunk_size,
                        compression=_COMPRESSION[opts.compression])
        writer.start(profile='ros2', library='ros_sphere_robot.core.recording (recovered)')
        schema_ids: dict[int, int] = {}
        channel_ids: dict[int, int] = {}
        for schema, channel, message in _scan(src):
            if channel.id not in channel_ids:
                sid = 0
                if schema is not None:
                    if schema.id not in schema_ids:
                        schema_ids[schema.id] = writer.register_schema(schema.name,
                                                                       schema.encoding,
                                                                       schema.data)
                    sid = schema_ids[schema.id]
                channel_ids[channel.id] = writer.register_channel(
                    channel.topic, channel.message_encoding, sid, dict(channel.metadata))
            writer.add_message(channel_ids[channel.id], message.log_time, message.data,
                               message.publish_time, message.sequence)
        recovered = BagInfo(path=bag_dir, files=(file,), starting_time_ns=info.starting_time_ns,
                            duration_ns=info.duration_ns, message_count=info.message_count,
                            topics=info.topics, complete=True,
                            ros_distro=info.ros_distro or opts.ros_distro,
                            custom_data=info.custom_data)
        writer.add_metadata('rosbag2', {'serialized_metadata': _dump(
            _metadata_dict(recovered))})
        writer.finish()
    os.replace(tmp, file)
    if in_bag_dir:
        _write_metadata_yaml(recovered)
    return recovered


def _try_lock(fd: int, kind: int) -> bool:
    """Take a non-blocking ``flock`` (released when ``fd`` closes); False if another holds it."""
    try:
        fcntl.flock(fd, kind | fcntl.LOCK_NB)
    except BlockingIOError:
        return False
    except OSError:
        return True  # no locks on this file system: nothing tells a live writer apart
    return True


def bag_in_use(path: str | Path) -> bool:
    """
    Tell whether a live :class:`BagWriter`, in any process, is writing this bag.

    The writer holds its file with an exclusive ``flock`` that the kernel drops when the
    process ends, even by SIGKILL: an unfinished bag nobody holds was abandoned.

    Raises
    ------
    BagError
        When the path holds no MCAP file.

    """
    file = resolve_bag_file(path)
    with open(file, 'rb') as stream:
        return not _try_lock(stream.fileno(), fcntl.LOCK_SH)


@dataclass(frozen=True)
class OpenedBag:
    """
    A bag as :func:`open_bag` left it.

    Attributes
    ----------
    info : BagInfo
        Its summary (after recovery, if it was recovered).
    recovered : bool
        Whether it was unfinished and has been rewritten into a finished bag.
    note : str
        One line for the user when the bag was unfinished (what was done, how many messages
        there are); empty for a finished bag.

    """

    info: BagInfo
    recovered: bool = False
    note: str = ''


def open_bag(path: str | Path, recover: bool = True,
             options: BagWriterOptions | None = None) -> OpenedBag:
    """
    Open a bag for reading; recover it first when its writer was killed.

    A finished bag is returned as it is. An unfinished one (no summary) that no live writer
    holds is rewritten by :func:`recover_bag` when ``recover`` is true, so that every reader
    (``rosbags``, ``mcap``, ``ros2 bag``) opens it afterwards. A bag still being written, one
    that cannot be rewritten (read-only directory, full disk) or ``recover=False`` are left
    as they are: the readers of this module read them up to their last flushed chunk.

    Parameters
    ----------
    path : str or Path
        Bag directory or ``.mcap`` file.
    recover : bool
        Rewrite an abandoned unfinished bag into a finished one.
    options : BagWriterOptions, optional
        For the rewritten file.

    Returns
    -------
    OpenedBag

    Raises
    ------
    BagError
        When the path holds no readable MCAP file.

    """
    info = read_bag_info(path)
    if info.complete:
        return OpenedBag(info)
    where = info.path if Path(path).is_dir() else resolve_bag_file(path)
    kept = f'{info.message_count} messages'
    if bag_in_use(path):
        return OpenedBag(info, note=f'{where} is still being recorded: reading the {kept} of '
                                    'its flushed chunks')
    if not recover:
        return OpenedBag(info, note=f'{where} is unfinished (its recorder was killed): reading '
                                    f'the {kept} of its flushed chunks, not rewriting it')
    try:
        recovered = recover_bag(path, options)
    except OSError as exc:  # BagError too: read-only, taken by a writer meanwhile
        return OpenedBag(info, note=f'{where} is unfinished (its recorder was killed) and '
                                    f'cannot be recovered ({exc}): reading the {kept} of its '
                                    'flushed chunks')
    return OpenedBag(recovered, recovered=True,
                     note=f'{where} was unfinished (its recorder was killed): recovered into a '
                          f'finished bag, {recovered.message_count} messages kept (every '
                          'flushed chunk; the unflushed tail is lost)')


def recover_abandoned_bags(parent: str | Path, prefix: str = 'rosbag2',
                           options: BagWriterOptions | None = None,
                           subdir: str = '') -> list[str]:
    """
    Recover the unfinished bags a killed recorder left in ``parent``: what a recorder does first.

    Every bag directory ``parent/<prefix>_*`` (the names :func:`new_bag_dir` gives) that is
    unfinished and that no live writer holds is rewritten as :func:`open_bag` does; finished
    bags and bags still being written (another robot's recorder) are left alone.

    Parameters
    ----------
    parent : str or Path
        Where the recorder creates its bags (a missing directory holds none).
    prefix : str
        This recorder's bag name prefix.
    options : BagWriterOptions, optional
        For the rewritten files.
    subdir : str
        The bag's directory inside each ``<prefix>_*`` directory ('' : that directory).

    Returns
    -------
    list of str
        One line per unfinished bag found (:attr:`OpenedBag.note`), oldest first.

    """
    parent = Path(parent)
    if not parent.is_dir():
        return []
    notes = []
    for run in sorted(parent.glob(f'{prefix}_*' if prefix else '*')):
        bag = run / subdir if subdir else run
        if not bag.is_dir() or not any(bag.glob('*.mcap')):
            continue
        try:
            if bag_in_use(bag):
                continue
            opened = open_bag(bag, recover=True, options=options)
        except BagError as exc:      # not an MCAP bag after all: someone else's directory
            notes.append(f'{bag} left as it is: {exc}')
            continue
        if opened.note:
            notes.append(opened.note)
    return notes


# --------------------------------------------------------------------------- playback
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


# --------------------------------------------------------------------------- topic selection
def expand_pattern(pattern: str, namespace: str) -> str:
    """Return an absolute topic pattern: relative patterns are taken under ``namespace``."""
    if pattern.startswith('/'):
        return pattern
    ns = '/' + namespace.strip('/') if namespace.strip('/') else ''
    return f'{ns}/{pattern}'


def topic_selected(name: str, patterns: Sequence[str], exclude: Sequence[str] = (),
                   namespace: str = '/') -> bool:
    """
    Tell whether a topic is to be recorded.

    Parameters
    ----------
    name : str
        Absolute topic name.
    patterns : sequence of str
        ``fnmatch`` patterns (``*`` also matches ``/``); relative ones are under ``namespace``,
        so ``'*'`` is "every topic of this robot".
    exclude : sequence of str
        Patterns that win over ``patterns``.
    namespace : str
        The recorder's namespace (``/robot1``).

    Returns
    -------
    bool

    """
    if any(fnmatch.fnmatchcase(name, expand_pattern(p, namespace)) for p in exclude):
        return False
    return any(fnmatch.fnmatchcase(name, expand_pattern(p, namespace)) for p in patterns)


def remap_topic(name: str, remaps: Mapping[str, str]) -> str:
    """
    Apply topic remappings: an exact match first, else the longest namespace prefix.

    Parameters
    ----------
    name : str
        Absolute topic name.
    remaps : mapping of str to str
        ``{'/robot1/goal_path': '/robot2/goal_path'}`` renames one topic;
        ``{'/robot1': '/robot2'}`` moves every topic under ``/robot1``.

    Returns
    -------
    str
        The remapped name (``name`` when nothing matches).

    """
    if name in remaps:
        return remaps[name]
    best = ''
    for src in remaps:
        prefix = src.rstrip('/')
        if prefix and name.startswith(prefix + '/') and len(prefix) > len(best):
            best = prefix
    if not best:
        return name
    return remaps[best if best in remaps else best + '/'].rstrip('/') + name[len(best):]
