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
Benchmark of the continuous mode: planning time of the three measured paths (issue 16).

Run: ``python bench/bench_continuous.py`` (``--repeat N``). Prints figures; it is not a
pass/fail test (target of issue 16: <= 50 ms to plan a 2 m path, so a live replan fits in the
generator's margin). Times are CPU times of this process (``time.process_time``) and wall
times, median and best of the repeats, after one warm-up plan (kernel loading), for
``plan_continuous`` with the shipped limits (config/trajectory_generator.yaml) on:

* ``quarter_circle_line`` (1.79 m), ``figure_eight`` (6.1 m), ``nav2_corner`` (3.0 m, 200
  poses): ``tools/curve_paths.py``;
* a 2 m path: the first 2 m of the figure-eight (the issue's target case);
* a replan while moving: ``splice_continuous`` of the quarter-circle plan 1.8 s in (on the
  arc, 0.27 m/s) onto a new path (a live replan must fit in ``replan_margin_s``, 0.3 s).

With each: the plan's length, duration, samples, and how the time splits between the curve
fit, the time law and the rest (the lean, orientation, gimbal and full-model evaluation).
"""

import argparse
import statistics
import time

import numpy as np
from ros_sphere_robot.core.model import SphereParams, SphereState
from ros_sphere_robot.core.planner import PlanLimits
from ros_sphere_robot.core.reference import (ContinuousOptions, plan_continuous,
                                             ReferenceOptions)
from ros_sphere_robot.core.reference.curve import fit_curve, time_law
from ros_sphere_robot.core.reference.splice import splice_continuous
from ros_sphere_robot.tools.curve_paths import figure_eight, PATHS

LIMITS = PlanLimits(max_swing_rad=0.2, max_swing_rate_rad_s=2.0, min_duration_s=0.2,
                    max_duration_s=4.0)
GIMBAL = ReferenceOptions(max_gimbal_rate_rad_s=24.0)


def _first_metres(points, length):
    steps = np.hypot(*np.diff(np.vstack([[0.0, 0.0], points]), axis=0).T)
    return points[np.cumsum(steps) <= length]


def _timed(fun, repeat):
    cpu, wall = [], []
    for _ in range(repeat):
        c0, w0 = time.process_time(), time.perf_counter()
        out = fun()
        cpu.append(1e3 * (time.process_time() - c0))
        wall.append(1e3 * (time.perf_counter() - w0))
    return out, cpu, wall


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[1])
    parser.add_argument('--repeat', type=int, default=9, help='plans per path')
    args = parser.parse_args()
    params, start, options = SphereParams(), SphereState.at_rest(), ContinuousOptions()
    cases = dict(PATHS)
    cases['first_2_m'] = lambda: _first_metres(figure_eight(), 2.0)
    plan_continuous(start, cases['quarter_circle_line'](), params, LIMITS, options, GIMBAL)
    print(f'plan_continuous, {args.repeat} repeats, median (best) CPU / wall ms')
    for name, make in cases.items():
        pts = make()
        traj, cpu, wall = _timed(
            lambda: plan_continuous(start, pts, params, LIMITS, options, GIMBAL), args.repeat)
        poly = np.vstack([[0.0, 0.0], pts])
        curve, c_fit, _ = _timed(lambda: fit_curve(poly, options.tolerance_m,
                                                   options.corner_fraction,
                                                   options.max_corner_m), args.repeat)
        _, c_law, _ = _timed(lambda: time_law(curve, options.max_speed_mps,
                                              options.max_accel_mps2,
                                              options.max_lateral_accel_mps2,
                                              options.smoothing_window_s,
                                              1.0 / options.sample_rate_hz), args.repeat)
        info = traj.info
        print(f'  {name:20s} {info.length_m:5.2f} m, {info.duration_s:5.2f} s, '
              f'{len(traj.arrays.t):5d} samples: CPU {statistics.median(cpu):6.1f} '
              f'({min(cpu):5.1f}) ms, wall {statistics.median(wall):6.1f} ({min(wall):5.1f}) '
              f'ms; curve fit {statistics.median(c_fit):5.1f} ms, time law '
              f'{statistics.median(c_law):4.1f} ms')
    old = plan_continuous(start, cases['quarter_circle_line'](), params, LIMITS, options,
                          GIMBAL)
    new, cpu, wall = _timed(lambda: splice_continuous(old, 1.8, [[1.0, 0.8], [1.4, 1.0]], params,
                                                      LIMITS, options, GIMBAL), args.repeat)
    print(f'  splice while moving  {new.info.length_m:5.2f} m, {new.duration:5.2f} s: CPU '
          f'{statistics.median(cpu):6.1f} ({min(cpu):5.1f}) ms, wall '
          f'{statistics.median(wall):6.1f} ({min(wall):5.1f}) ms')


if __name__ == '__main__':
    main()
