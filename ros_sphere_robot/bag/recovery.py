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
Unfinished bags: a live recording told from an abandoned one, recovery, opening for reading.

A writer killed before :meth:`~ros_sphere_robot.bag.writer.BagWriter.close` leaves a file
without a summary, which the readers of :mod:`ros_sphere_robot.bag.reader` still read up to
its last flushed chunk. A live writer holds its file with an exclusive ``flock`` that the
kernel drops when the process dies, however it dies: :func:`bag_in_use` tells the two apart.
:func:`recover_bag` rewrites an abandoned bag into a complete one (like ``ros2 bag reindex``),
:func:`open_bag` does that on open when no live writer holds the file and the bag is writable,
and :func:`recover_abandoned_bags` does it for every abandoned bag of one recorder's prefix.
"""

from __future__ import annotations

from dataclasses import dataclass
import fcntl
import os
from pathlib import Path

from mcap.writer import Writer
from ros_sphere_robot.bag.metadata import BagInfo, metadata_dict, write_metadata_yaml
from ros_sphere_robot.bag.reader import read_bag_info, resolve_bag_file, scan_chunks
from ros_sphere_robot.bag.writer import BagWriterOptions, COMPRESSION
from ros_sphere_robot.bag.yamltext import dump
from ros_sphere_robot.core.errors import BagError

__all__ = ['recover_bag', 'recover_abandoned_bags', 'bag_in_use', 'OpenedBag', 'open_bag']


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
            write_metadata_yaml(info)
        return info
    if not os.access(bag_dir, os.W_OK) or not os.access(file, os.W_OK):
        raise BagError(f'{file} is read-only: not rewritten')
    opts = options or BagWriterOptions()
    tmp = file.with_name(file.name + '.recovering')
    if tmp.exists():
        tmp.unlink()
    with open(file, 'rb') as src, open(tmp, 'xb') as dst:
        writer = Writer(dst, chunk_size=opts.chunk_size,
                        compression=COMPRESSION[opts.compression])
        writer.start(profile='ros2', library='ros_sphere_robot.bag (recovered)')
        schema_ids: dict[int, int] = {}
        channel_ids: dict[int, int] = {}
        for schema, channel, message in scan_chunks(src):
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
        writer.add_metadata('rosbag2', {'serialized_metadata': dump(
            metadata_dict(recovered))})
        writer.finish()
    os.replace(tmp, file)
    if in_bag_dir:
        write_metadata_yaml(recovered)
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
    as they are: the readers of :mod:`~ros_sphere_robot.bag.reader` read them up to their
    last flushed chunk.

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
