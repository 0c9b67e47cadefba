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
Message definitions and RIHS01 type hashes of the installed interface packages, without ROS.

:class:`TypeLibrary` reads ``share/<pkg>/<ns>/<Type>.msg`` and ``.json`` along
``AMENT_PREFIX_PATH`` (the files the interface packages install; no message module is
imported) and builds the ``ros2msg`` schema rosbag2 stores: the type's ``.msg`` text followed,
for each dependency (depth first, each once, in sorted order as rosbag2's
``LocalMessageDefinitionSource`` does), by a line of 80 ``=``, a line ``MSG: pkg/Type`` and
that type's text. :func:`full_type_name` normalises ``pkg/Type`` to ``pkg/msg/Type``. The
module only reads files and environment variables.
"""

from __future__ import annotations

import json
import os
from pathlib import Path
import re
from typing import Sequence

from ros_sphere_robot.core.errors import BagError, InvalidInputError

__all__ = ['TypeLibrary', 'full_type_name']

_SEPARATOR = '=' * 80
_PRIMITIVES = frozenset({'bool', 'byte', 'char', 'float32', 'float64', 'int8', 'uint8',
                         'int16', 'uint16', 'int32', 'uint32', 'int64', 'uint64', 'string',
                         'wstring'})
# The same field-type pattern rosbag2's LocalMessageDefinitionSource uses.
_FIELD_TYPE = re.compile(r'(?:^|\n)\s*([a-zA-Z0-9_/]+)(?:\[[^\]]*\])?\s+')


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
