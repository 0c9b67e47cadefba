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
Small compiled numerics shared by the kernels (numba, ``cache=True``; private module).

One home for the pieces the plant's dynamics (``core/dynamics.py``) and the controller's
kernel (``core/_fat_kernels.py``) both need, without allocation where it matters:

* :func:`rotation_scalars` / :func:`rotation_into`: the rotation matrix of a scalar-last
  quaternion (x, y, z, w), normalised implicitly (``v_floor = R v_shell``, as
  ``kinematics.quat_to_matrix``);
* :func:`cross`: the 3-vector cross product;
* :func:`solve` and :func:`solve_inplace`: small dense linear solves by Gaussian elimination
  with partial pivoting (5x5 and below: faster than a LAPACK call at these sizes); a zero pivot
  gives NaN, which the callers' finiteness checks report.
"""

from __future__ import annotations

from numba import njit
import numpy as np
from numpy.typing import NDArray

FloatArray = NDArray[np.float64]


@njit(cache=True)
def rotation_scalars(qx: float, qy: float, qz: float, qw: float) -> tuple:  # pragma: no cover
    """Return R of a quaternion as 9 floats, row by row (no array, no allocation)."""
    s = 2.0 / (qx * qx + qy * qy + qz * qz + qw * qw)
    return (1.0 - s * (qy * qy + qz * qz), s * (qx * qy - qz * qw), s * (qx * qz + qy * qw),
            s * (qx * qy + qz * qw), 1.0 - s * (qx * qx + qz * qz), s * (qy * qz - qx * qw),
            s * (qx * qz - qy * qw), s * (qy * qz + qx * qw), 1.0 - s * (qx * qx + qy * qy))


@njit(cache=True)
def rotation_into(qx: float, qy: float, qz: float, qw: float,
                  rot: FloatArray) -> None:  # pragma: no cover
    """Fill ``rot`` (3, 3) with R of a quaternion."""
    r = rotation_scalars(qx, qy, qz, qw)
    for i in range(3):
        for j in range(3):
            rot[i, j] = r[3 * i + j]


@njit(cache=True)
def cross(a: FloatArray, b: FloatArray) -> FloatArray:  # pragma: no cover
    """Return a x b (3,)."""
    out = np.empty(3)
    out[0] = a[1] * b[2] - a[2] * b[1]
    out[1] = a[2] * b[0] - a[0] * b[2]
    out[2] = a[0] * b[1] - a[1] * b[0]
    return out


@njit(cache=True)
def solve_inplace(A: FloatArray, b: FloatArray, out: FloatArray) -> None:  # pragma: no cover
    """Solve A out = b (n x n, vector b); A and b are destroyed."""
    n = b.shape[0]
    for c in range(n):
        piv = c
        best = abs(A[c, c])
        for r in range(c + 1, n):
            v = abs(A[r, c])
            if v > best:
                best = v
                piv = r
        if piv != c:
            for j in range(c, n):
                tmp = A[c, j]
                A[c, j] = A[piv, j]
                A[piv, j] = tmp
            tmp = b[c]
            b[c] = b[piv]
            b[piv] = tmp
        d = A[c, c]
        if d == 0.0:
            d = np.nan
        inv = 1.0 / d
        for r in range(c + 1, n):
            f = A[r, c] * inv
            if f != 0.0:
                for j in range(c + 1, n):
                    A[r, j] -= f * A[c, j]
                b[r] -= f * b[c]
    for c in range(n - 1, -1, -1):
        acc = b[c]
        for j in range(c + 1, n):
            acc -= A[c, j] * out[j]
        d = A[c, c]
        out[c] = acc / d if d != 0.0 else np.nan


@njit(cache=True)
def solve(A: FloatArray, B: FloatArray) -> FloatArray:  # pragma: no cover
    """Return X with A X = B (n x n, n x m); A and B are left unchanged."""
    n = A.shape[0]
    m = B.shape[1]
    X = np.empty((n, m))
    a = np.empty((n, n))
    b = np.empty(n)
    col = np.empty(n)
    for j in range(m):
        for r in range(n):
            for k in range(n):
                a[r, k] = A[r, k]
            b[r] = B[r, j]
        solve_inplace(a, b, col)
        for r in range(n):
            X[r, j] = col[r]
    return X
