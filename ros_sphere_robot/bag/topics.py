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
Topic selection and remapping: which topics a recorder takes, under which names a player sends.

Patterns are ``fnmatch`` patterns (``*`` also matches ``/``); relative ones are taken under the
node's namespace (:func:`expand_pattern`, :func:`topic_selected`). :func:`remap_topic` renames
one topic or moves every topic of a namespace.
"""

from __future__ import annotations

import fnmatch
from typing import Mapping, Sequence

__all__ = ['expand_pattern', 'topic_selected', 'remap_topic']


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
