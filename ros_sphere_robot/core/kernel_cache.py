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
Where the compiled (numba ``cache=True``) kernels are cached: a user cache, not the sources.

numba caches next to the source file when it can write there, which with ``colcon build
--symlink-install`` is the source tree (``core/__pycache__``). Imported before any kernel
module (by ``core/__init__``), this module points numba's cache at
``$XDG_CACHE_HOME/ros_sphere_robot/numba`` (default ``~/.cache/...``) unless the user set
``NUMBA_CACHE_DIR``. numba keys each entry by the source file's path and modification time,
so two checkouts never share (or spoil) an entry. :func:`kernels_cached` tells a node whether
this installation's kernels are already compiled: if not, it logs that the first start
compiles them.
"""

from __future__ import annotations

import hashlib
import os
from pathlib import Path

import numba

__all__ = ['cache_dir', 'kernels_cached']


def cache_dir() -> Path:
    """Return the directory of numba's cache (``NUMBA_CACHE_DIR`` or the user cache)."""
    given = os.environ.get('NUMBA_CACHE_DIR')
    if given:
        return Path(given)
    base = os.environ.get('XDG_CACHE_HOME') or str(Path.home() / '.cache')
    return Path(base) / 'ros_sphere_robot' / 'numba'


def kernels_cached() -> bool:
    """Return whether compiled kernels of this package's sources are in the cache."""
    # numba's _UserProvidedCacheLocator: <cache>/<dir name>_<sha1 of the absolute dir>
    core = os.path.dirname(os.path.abspath(__file__))
    entry = cache_dir() / f'{os.path.basename(core)}_{hashlib.sha1(core.encode()).hexdigest()}'
    return entry.is_dir() and any(entry.glob('*.nbi'))


if not os.environ.get('NUMBA_CACHE_DIR'):
    numba.config.CACHE_DIR = str(cache_dir())
