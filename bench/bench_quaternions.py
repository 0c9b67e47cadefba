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
Benchmark of the quaternion helpers of ``core/kinematics.py`` against scipy's ``Rotation``.

Run: ``python bench/bench_quaternions.py`` (``--help`` for options). For each operation the
helpers offer, the median time per call [us] of the helper and of the scipy equivalent, on
one quaternion (what the nodes and the controller's Python paths do per message) and on a
batch (what the planner and the sampled trajectory do per plan), and the ratio
scipy / helper (> 1: the helper is faster). The results are checked to agree before timing.
Each figure is the median over repeats of the mean of a batch of calls (wall clock, one
thread). Not a pass/fail test; the figures are for the machine it runs on.
"""

import argparse
import os
import time

import numpy as np
from ros_sphere_robot.core import kinematics as kin
from scipy.spatial.transform import Rotation


def _time_us(fn, calls, repeats):
    fn()
    means = []
    for _ in range(repeats):
        start = time.perf_counter()
        for _ in range(calls):
            fn()
        means.append((time.perf_counter() - start) / calls * 1e6)
    return float(np.median(means))


def _same_rotation(a, b):
    """Quaternion arrays equal up to sign per row (q and -q are one rotation)."""
    a = np.atleast_2d(a)
    b = np.atleast_2d(b)
    sign = np.sign(np.sum(a * b, axis=-1, keepdims=True))
    return np.allclose(a, b * sign, atol=1e-12)


def _cases(n, rng):
    q1 = Rotation.random(random_state=rng).as_quat()
    q2 = Rotation.random(random_state=rng).as_quat()
    v1 = rng.normal(size=3)
    qn = Rotation.random(n, random_state=rng).as_quat()
    qm = Rotation.random(n, random_state=rng).as_quat()
    vn = rng.normal(size=(n, 3))
    r1, r2, rn, rm = (Rotation.from_quat(q) for q in (q1, q2, qn, qm))
    yield ('multiply, one', lambda: kin.quat_multiply(q1, q2),
           lambda: (r1 * r2).as_quat(), _same_rotation)
    yield (f'multiply, {n}', lambda: kin.quats_multiply(qn, qm),
           lambda: (rn * rm).as_quat(), _same_rotation)
    yield ('to matrix, one', lambda: kin.quat_to_matrix(q1),
           lambda: Rotation.from_quat(q1).as_matrix(), np.allclose)
    yield (f'to matrix, {n}', lambda: kin.quats_to_matrices(qn),
           lambda: Rotation.from_quat(qn).as_matrix(), np.allclose)
    yield ('from rotation vector, one', lambda: kin.quat_from_rotvec(v1),
           lambda: Rotation.from_rotvec(v1).as_quat(), _same_rotation)
    yield (f'from rotation vector, {n}', lambda: kin.quats_from_rotvecs(vn),
           lambda: Rotation.from_rotvec(vn).as_quat(), _same_rotation)
    yield ('to rotation vector, one', lambda: kin.quat_to_rotvec(q1),
           lambda: Rotation.from_quat(q1).as_rotvec(), np.allclose)
    yield (f'to rotation vector, {n}', lambda: kin.quats_to_rotvecs(qn),
           lambda: Rotation.from_quat(qn).as_rotvec(), np.allclose)
    yield ('conjugate, one', lambda: kin.quat_conjugate(q1),
           lambda: r1.inv().as_quat(), _same_rotation)
    yield ('orientation error, one', lambda: kin.orientation_error(q1, q2),
           lambda: (r2.inv() * r1).magnitude(), np.allclose)
    yield ('matrix to quaternion, one',
           lambda: kin.matrix_to_quat(Rotation.from_quat(q1).as_matrix()),
           lambda: Rotation.from_matrix(Rotation.from_quat(q1).as_matrix()).as_quat(),
           _same_rotation)


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.split('\n\n')[0])
    parser.add_argument('--batch', type=int, default=1000, help='batch size (1000)')
    parser.add_argument('--calls', type=int, default=2000, help='calls per repeat (2000)')
    parser.add_argument('--repeats', type=int, default=7, help='repeats (7)')
    args = parser.parse_args()
    rng = np.random.default_rng(0)
    print(f'quaternion helpers vs scipy Rotation ({os.cpu_count()} CPUs, '
          f'batch {args.batch}); median us per call')
    print(f'{"operation":30s} {"helper":>10s} {"scipy":>10s} {"scipy/helper":>13s}')
    for name, ours, theirs, agree in _cases(args.batch, rng):
        assert agree(ours(), theirs()), f'{name}: helper and scipy disagree'
        calls = args.calls if ', one' in name else max(20, args.calls // 50)
        t_ours = _time_us(ours, calls, args.repeats)
        t_theirs = _time_us(theirs, calls, args.repeats)
        print(f'{name:30s} {t_ours:10.2f} {t_theirs:10.2f} {t_theirs / t_ours:12.1f}x')


if __name__ == '__main__':
    main()
