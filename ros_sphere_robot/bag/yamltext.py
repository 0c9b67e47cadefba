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
YAML emitters of the bag metadata: PyYAML without aliases, and a fast block-style emitter.

:func:`dump` is PyYAML's safe dumper without anchors and aliases (the ``rosbag2`` metadata
record, ``offered_qos_profiles``). :func:`fast_dump` emits the same document, once parsed, in a
fraction of the time: ``metadata.yaml`` is rewritten at every flush. Helpers of the other
modules of :mod:`ros_sphere_robot.bag`, not re-exported by the package.
"""

from __future__ import annotations

import json
import math
import re
from typing import Any, Mapping

import yaml

__all__ = ['dump', 'fast_dump', 'Verbatim']


class _Dumper(yaml.SafeDumper):
    """Plain YAML without anchors and aliases (repeated mappings are written out)."""

    def ignore_aliases(self, data: Any) -> bool:
        return True


def dump(data: Any) -> str:
    """Return block-style YAML of ``data`` from PyYAML's safe dumper, keys unsorted."""
    return yaml.dump(data, Dumper=_Dumper, sort_keys=False, default_flow_style=False)


_PLAIN_KEY = re.compile(r'[A-Za-z_][A-Za-z0-9_]*\Z')
# Words YAML 1.1 reads as booleans or null: such keys are quoted too.
_KEYWORDS = frozenset({'y', 'n', 'yes', 'no', 'on', 'off', 'true', 'false', 'null'})


class Verbatim(str):
    """A mapping already emitted by :func:`fast_dump` (its lines, unindented)."""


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


def fast_dump(data: Mapping[str, Any]) -> str:
    """
    Emit block-style YAML of plain data (mappings, sequences, str, int, float, bool, None).

    Once parsed, the same document as :func:`dump` (every string double-quoted), at a fraction
    of the cost: PyYAML's emitter takes tens of milliseconds for the metadata of a dozen
    topics, too long to rewrite ``metadata.yaml`` at every flush. A :class:`Verbatim` value is
    a mapping emitted before (the writer keeps each topic's), indented into place.
    """
    lines: list[str] = []

    def block(node: Any, pad: str) -> None:
        if isinstance(node, Mapping):
            for key, value in node.items():
                name = str(key)
                if not _PLAIN_KEY.match(name) or name.lower() in _KEYWORDS:
                    name = json.dumps(name, ensure_ascii=False)
                if isinstance(value, Verbatim) and value:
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
