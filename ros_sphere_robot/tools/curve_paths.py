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
The three curved goal paths of the continuous mode's measurements (issue 16).

Each is a dense list of points after the start (0, 0), heading +x at the start (the example
robot's shell axle, floor y at the identity attitude, is then its rolling axis):

* :func:`quarter_circle_line`: a quarter circle of radius 0.5 m turning left, then 1 m
  straight (1.79 m);
* :func:`figure_eight`: a lemniscate of Gerono 2 m long and 1 m wide, turned by 45 deg so
  that it starts along +x, back to the start (5.4 m);
* :func:`nav2_corner`: 200 poses like a Nav2 plan around a corner: 1.5 m straight, a
  0.4 m-radius left turn, 0.9 m straight, spaced about 1.5 cm, with 2 mm of seeded
  jitter (a planner's grid).

Units: metres, floor frame (REP 103).
"""

from __future__ import annotations

import math

import numpy as np
from numpy.typing import NDArray

__all__ = ['PATHS', 'quarter_circle_line', 'figure_eight', 'nav2_corner']

FloatArray = NDArray[np.float64]


def quarter_circle_line(radius: float = 0.5, line_m: float = 1.0,
                        spacing: float = 0.01) -> FloatArray:
    """Return the quarter circle (radius ``radius``, turning left) then a straight line."""
    n_arc = max(2, int(math.ceil(0.5 * math.pi * radius / spacing)))
    th = np.linspace(-0.5 * math.pi, 0.0, n_arc + 1)[1:]
    arc = np.column_stack([radius * np.cos(th), radius + radius * np.sin(th)])
    n_line = max(1, int(math.ceil(line_m / spacing)))
    y = radius + np.linspace(0.0, line_m, n_line + 1)[1:]
    return np.vstack([arc, np.column_stack([np.full(n_line, radius), y])])


def figure_eight(extent_m: float = 2.0, spacing: float = 0.01) -> FloatArray:
    """Return a figure-eight (lemniscate of Gerono) ``extent_m`` long, from and to (0, 0)."""
    a = 0.5 * extent_m
    n = max(16, int(math.ceil(2.7 * extent_m / spacing)))
    u = np.linspace(0.0, 2.0 * math.pi, n + 1)[1:]
    x, y = a * np.sin(u), a * np.sin(u) * np.cos(u)
    c = s = math.sqrt(0.5)     # start heading (1, 1) / sqrt(2) turned onto +x
    pts = np.column_stack([c * x + s * y, -s * x + c * y])
    pts[-1] = 0.0
    return pts


def nav2_corner(n_poses: int = 200, seed: int = 0, jitter_m: float = 0.002) -> FloatArray:
    """Return ``n_poses`` points like a Nav2 plan around a corner (seeded jitter)."""
    first, radius, last = 1.5, 0.4, 0.9
    total = first + 0.5 * math.pi * radius + last
    s = np.linspace(0.0, total, n_poses + 1)[1:]
    pts = np.empty((n_poses, 2))
    for i, si in enumerate(s):
        if si <= first:
            pts[i] = (si, 0.0)
        elif si <= first + 0.5 * math.pi * radius:
            th = (si - first) / radius
            pts[i] = (first + radius * math.sin(th), radius - radius * math.cos(th))
        else:
            pts[i] = (first + radius, radius + si - first - 0.5 * math.pi * radius)
    rng = np.random.default_rng(seed)
    pts[:-1] += rng.normal(0.0, jitter_m, size=(n_poses - 1, 2))
    return pts


PATHS = {'quarter_circle_line': quarter_circle_line, 'figure_eight': figure_eight,
         'nav2_corner': nav2_corner}
